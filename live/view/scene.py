"""The 3D part of a frame: floor, avatar, trail, planned path, boundaries.

``Scene`` owns the GL programs and buffers of one context and draws a
``ViewState`` through an ``OrbitCamera`` into whatever framebuffer is bound
(a window's, or the offscreen one). It holds no window and reads no clock:
the beat flash comes from the state's own times.
"""
from __future__ import annotations

import math

import numpy as np
from pyglet import gl

from live.body.rig import FK, Rig, forward_kinematics, rest_pose
from live.view import shaders
from live.view.avatar import AvatarDrawer, avatar_model
from live.view.camera import OrbitCamera, gl_matrix
from live.view.geometry import (
    Eyes,
    body_instances,
    capsule_eyes,
    eye_instances,
    floor_tiles,
    marker_instances,
    ribbon,
    ring_strip,
    unit_cylinder,
    unit_sphere,
)
from live.view.gpu import InstancedMesh, Strip, program
from live.view.state import ViewState
from live.view.theme import Theme

RING_SPEED = 2.5        # m/s: how fast the beat ring spreads from the feet
RING_START_M = 0.2      # its radius at the beat
RING_WIDTH_M = 0.08
FLASH_FLOOR = 0.02      # below this the flash is invisible: skip the ring
REFERENCE_HEIGHT_PX = 720.0


def beat_flash(age: float | None, decay_s: float) -> float:
    """1 at a beat, e^-3 after ``decay_s``... 0 without beats."""
    if age is None or decay_s <= 0:
        return 0.0
    return math.exp(-3.0 * age / decay_s) if age < 3.0 * decay_s else 0.0


class Scene:
    def __init__(self, theme: Theme | None = None) -> None:
        self.theme = theme or Theme()
        self.limb_program = program(shaders.LIMB_VERTEX, shaders.LIMB_FRAGMENT)
        self.sphere_program = program(shaders.SPHERE_VERTEX, shaders.SPHERE_FRAGMENT)
        self.floor_program = program(shaders.FLOOR_VERTEX, shaders.FLOOR_FRAGMENT)
        self.ribbon_program = program(shaders.RIBBON_VERTEX, shaders.RIBBON_FRAGMENT)
        cyl, sph = unit_cylinder(), unit_sphere()
        self.limbs = InstancedMesh(cyl.vertices, cyl.indices, (3, 3, 2, 3))
        # llvmpipe pays per triangle: small joints get a coarse sphere
        # (~190 triangles, plenty at their size on screen), the head a fine one.
        self.spheres = InstancedMesh(sph.vertices, sph.indices, (4, 3))
        fine = unit_sphere(16, 24)
        self.head = InstancedMesh(fine.vertices, fine.indices, (4, 3))
        self.eye_program = program(shaders.EYE_VERTEX, shaders.EYE_FRAGMENT)
        self.eyes = InstancedMesh(sph.vertices, sph.indices, (3, 3, 3, 3, 3))
        self._capsule_eyes: dict[int, tuple[Rig, Eyes]] = {}   # by id(rig), the rig kept alive
        self.ring_program = program(shaders.RING_VERTEX, shaders.RING_FRAGMENT)
        self.floor = Strip((3,), gl.GL_TRIANGLES, gl.GL_STATIC_DRAW)
        self._floor = floor_tiles(self.theme.floor_extent_m, self.theme.floor_tile_m)
        self.floor.buffer.upload(self._floor)
        self.ring = Strip((3,), gl.GL_TRIANGLE_STRIP, gl.GL_STATIC_DRAW)
        self._ring_vertices = ring_strip()
        self.ring.buffer.upload(self._ring_vertices)
        self.ribbon = Strip((3, 3, 3, 1, 1))
        self._avatars: dict[str, AvatarDrawer | None] = {}   # by the rig's source file
        self.skinned = True     # False: capsules even for a VRM rig (the benchmark compares)
        self._set_static_uniforms()

    def _set_static_uniforms(self) -> None:
        t = self.theme
        p = self.floor_program
        p.use()
        p["u_background"] = t.background
        p["u_tile_a"], p["u_tile_b"], p["u_accent"] = t.floor_a, t.floor_b, t.accent
        p["u_extent"] = t.floor_extent_m
        p.stop()
        p = self.ring_program
        p.use()
        p["u_colour"], p["u_width"] = t.accent, RING_WIDTH_M
        p.stop()

    def draw(self, state: ViewState, camera: OrbitCamera, width: int, height: int) -> None:
        """Clear and draw the 3D scene into the bound framebuffer (viewport set here)."""
        t = self.theme
        gl.glViewport(0, 0, width, height)
        gl.glClearColor(*t.background, 1.0)
        gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
        gl.glEnable(gl.GL_DEPTH_TEST)
        gl.glDepthFunc(gl.GL_LESS)
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_BLEND)
        vp = gl_matrix(camera.view_projection(width, height))
        light = self._light(camera)

        age = state.beat_age()
        flash = beat_flash(age, t.beat_flash_s)
        centre = state.pose.root_position if state.pose is not None else np.zeros(3)
        p = self.floor_program
        p.use()
        p["u_vp"] = vp
        p["u_centre"] = (float(centre[0]), float(centre[2]))
        p["u_flash"] = flash
        self.floor.draw(self._floor, upload=False)

        avatar = self.avatar(state.rig)
        if avatar is not None and state.rig is not None and state.pose is not None:
            avatar.draw(state.rig, state.pose, vp, light, state.face)
            eyes = avatar.eyes(state.rig)
            if eyes is not None:
                self._draw_eyes(eyes, forward_kinematics(state.rig, state.pose), state, vp, light)
        elif state.rig is not None and state.pose is not None:
            fk = forward_kinematics(state.rig, state.pose)
            body = body_instances(state.rig, fk, t.part_colours())
            self._lit(self.limb_program, vp, light)
            self.limbs.draw(body.limbs)
            self._lit(self.sphere_program, vp, light)
            self.spheres.draw(body.spheres)
            self.head.draw(body.head)
            self._draw_eyes(self.capsule_eyes(state.rig), fk, state, vp, light)
        if len(state.boundaries):
            scale = state.rig.height / 1.75 if state.rig is not None else 1.0
            self._lit(self.sphere_program, vp, light)
            self.spheres.draw(marker_instances(state.boundaries, 0.025 * scale, t.boundary))

        if flash > FLASH_FLOOR:
            self._draw_ring(vp, centre, flash, age or 0.0)
        self._ribbons(state, vp, width, height)
        gl.glBindVertexArray(0)
        gl.glUseProgram(0)

    def avatar(self, rig: Rig | None) -> AvatarDrawer | None:
        """The skinned avatar of a VRM rig (uploaded on first use), or None:
        the capsule figure."""
        key = getattr(rig, "source", "") or ""
        if not self.skinned:
            return None
        if key not in self._avatars:
            model = avatar_model(rig)
            self._avatars[key] = AvatarDrawer(model) if model is not None else None
        return self._avatars[key]

    def capsule_eyes(self, rig: Rig) -> Eyes:
        kept = self._capsule_eyes.get(id(rig))
        if kept is None or kept[0] is not rig:
            kept = (rig, capsule_eyes(rig, forward_kinematics(rig, rest_pose(rig))))
            self._capsule_eyes[id(rig)] = kept
        return kept[1]

    def _draw_eyes(self, eyes: Eyes, fk: FK, state: ViewState, vp: tuple[float, ...],
                   light: tuple[float, float, float]) -> None:
        """The drawn eyes, their opening the face's blink (open without a face)."""
        blink = state.face.blink if state.face is not None else 0.0
        self._lit(self.eye_program, vp, light)
        self.eyes.draw(eye_instances(eyes, fk, blink, self.theme.eyes))

    def _draw_ring(self, vp: tuple[float, ...], centre: np.ndarray, flash: float, age: float) -> None:
        """The beat ring: spreads from the feet and fades with the flash."""
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE)     # additive: it lights the floor
        gl.glDepthMask(gl.GL_FALSE)
        p = self.ring_program
        p.use()
        p["u_vp"] = vp
        p["u_centre"] = (float(centre[0]), float(centre[2]))
        p["u_radius"] = RING_START_M + RING_SPEED * age
        p["u_alpha"] = min(1.0, 2.5 * flash)
        self.ring.draw(self._ring_vertices, upload=False)
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_BLEND)

    def _lit(self, p, vp: tuple[float, ...], light: tuple[float, float, float]) -> None:
        p.use()
        p["u_vp"] = vp
        p["u_light"] = light

    @staticmethod
    def _light(camera: OrbitCamera) -> tuple[float, float, float]:
        """A key light above and to the left of the viewer, so whatever the
        camera looks at is lit from the front."""
        v = camera.view_matrix()
        right, up, back = v[0, :3], v[1, :3], v[2, :3]
        d = back + 0.9 * up - 0.5 * right
        d /= np.linalg.norm(d)
        return (float(d[0]), float(d[1]), float(d[2]))

    def _ribbons(self, state: ViewState, vp: tuple[float, ...], width: int, height: int) -> None:
        if len(state.trail) < 2 and len(state.path) < 2:
            return
        t = self.theme
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        gl.glDepthMask(gl.GL_FALSE)    # see-through strips must not hide each other
        p = self.ribbon_program
        p.use()
        p["u_vp"] = vp
        p["u_half_viewport"] = (width / 2.0, height / 2.0)
        px = height / REFERENCE_HEIGHT_PX
        if len(state.path) >= 2:
            p["u_colour"], p["u_width"] = t.path, t.path_width_px * px
            self.ribbon.draw(ribbon(state.path, 0.95, 0.3))
        if len(state.trail) >= 2:
            p["u_colour"], p["u_width"] = t.trail, t.trail_width_px * px
            self.ribbon.draw(ribbon(state.trail, 0.0, 1.0))
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_BLEND)
