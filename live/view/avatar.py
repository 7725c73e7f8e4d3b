"""The user's VRM avatar drawn skinned, in place of the capsule figure.

``AvatarDrawer`` uploads a ``live.body.skin.SkinnedModel`` once (a vertex
array per primitive, a texture per image) and draws it each frame with the
joint matrices of the rig's pose, computed on the CPU (a few dozen 4x4s)
and read by the vertex shader from a float texture. Opaque and alpha-tested
primitives go first, blended ones after them without depth writes.

The frame's face reaches the avatar as its VRM expressions: the primitives
with morph targets (``Primitive.morphs``) get their bind-space positions
with the weights' deltas laid on, re-uploaded only when the weights change
(a blink, an easing expression), before the shader skins them. An avatar
with no Blink expression gets the drawn eyes instead (``eyes``,
live/view/geometry.py), as the capsule figure does.

``avatar_model(rig)`` decides whether a rig gets its avatar: a rig loaded
from a ``.vrm``/``.glb`` whose meshes load; otherwise (a built-in rig, or an
avatar without skin data, which is logged once) the capsules stay.
Must be created and used with the same GL context current.
"""
from __future__ import annotations

import ctypes
import logging

import numpy as np
from pyglet import gl

from live.body.gltf import GltfDataError, decode_rgba
from live.body.materials import Material
from live.body.rig import AVATAR_SUFFIXES, Pose, Rig, forward_kinematics, rest_pose
from live.body.skin import (
    Primitive,
    SkinError,
    SkinnedModel,
    joint_matrices,
    load_skinned,
    morphed_positions,
)
from live.motion.face import NEUTRAL, Face
from live.output.blend import BLEND_NAMES
from live.view import shaders
from live.view.geometry import Eyes, head_front_eyes
from live.view.gpu import Buffer, program

log = logging.getLogger(__name__)
_FIELDS = (("positions", 3), ("normals", 3), ("uvs", 2), ("colours", 4), ("slots", 4),
           ("weights", 4))
_failed: set[str] = set()        # sources already warned about: one line per file
# the Face fields the avatar's expressions show, by VRM 0.x preset name (lower case)
FACE_EXPRESSIONS = tuple((field, vrm0.lower()) for field, vrm0, _ in BLEND_NAMES if field)


def avatar_model(rig: Rig | None) -> SkinnedModel | None:
    """The skinned meshes of ``rig``'s avatar, or None to draw capsules."""
    source = getattr(rig, "source", "") or ""
    if not source.lower().endswith(AVATAR_SUFFIXES) or source in _failed:
        return None
    try:
        return load_skinned(source)
    except SkinError as err:
        _failed.add(source)
        log.warning("%s; drawing the capsule figure instead", err)
        return None


def expression_weights(face: Face | None) -> dict[str, float]:
    """The frame's expression weights by VRM 0.x preset name (lower case)."""
    face = face or NEUTRAL
    return {name: float(getattr(face, field)) for field, name in FACE_EXPRESSIONS}


def head_points(model: SkinnedModel) -> np.ndarray:
    """(k, 3) rest positions (character frame) of the vertices the Head moves
    (their heaviest slot's humanoid bone is the head)."""
    out = []
    heads = np.array([b == "head" for b in model.slot_bones], dtype=bool)
    for prim in model.primitives:
        slot = prim.slots[np.arange(len(prim.slots)), np.argmax(prim.weights, axis=1)]
        keep = heads[slot]
        if keep.any():
            m = model.bind[slot[keep]]
            p = prim.positions[keep].astype(np.float64)
            out.append(np.einsum("kij,kj->ki", m[:, :3, :3], p) + m[:, :3, 3])
    return np.concatenate(out) if out else np.zeros((0, 3))


def model_eyes(model: SkinnedModel, rig: Rig) -> Eyes | None:
    """The drawn eyes of an avatar without a Blink expression (None: it blinks itself)."""
    if "blink" in model.expressions:
        return None
    return head_front_eyes(head_points(model), rig, forward_kinematics(rig, rest_pose(rig)))


def _texture(rgba: np.ndarray, wrap: tuple[int, int]) -> int:
    ident = gl.GLuint()
    gl.glGenTextures(1, ctypes.byref(ident))
    gl.glBindTexture(gl.GL_TEXTURE_2D, ident.value)
    data = np.ascontiguousarray(rgba, dtype=np.uint8)
    gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
    gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGBA8, data.shape[1], data.shape[0], 0,
                    gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, data.ctypes.data)
    gl.glGenerateMipmap(gl.GL_TEXTURE_2D)
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MIN_FILTER, gl.GL_LINEAR_MIPMAP_LINEAR)
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MAG_FILTER, gl.GL_LINEAR)
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_WRAP_S, wrap[0])
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_WRAP_T, wrap[1])
    return ident.value


class _Part:
    """One primitive's vertex array: a buffer per attribute, and its indices."""

    def __init__(self, prim: Primitive, material: Material, texture: int) -> None:
        ident = gl.GLuint()
        gl.glGenVertexArrays(1, ctypes.byref(ident))
        self.vao = ident.value
        gl.glBindVertexArray(self.vao)
        self.buffers = []
        self.prim = prim
        for location, (name, width) in enumerate(_FIELDS):
            morphing = name == "positions" and bool(prim.morphs)
            buf = Buffer(usage=gl.GL_DYNAMIC_DRAW if morphing else gl.GL_STATIC_DRAW)
            buf.upload(np.asarray(getattr(prim, name), dtype=np.float32))
            gl.glEnableVertexAttribArray(location)
            gl.glVertexAttribPointer(location, width, gl.GL_FLOAT, gl.GL_FALSE, 0, 0)
            self.buffers.append(buf)
        self.indices = Buffer(gl.GL_ELEMENT_ARRAY_BUFFER, gl.GL_STATIC_DRAW)
        self.indices.upload(prim.indices)
        self.count = len(prim.indices)
        gl.glBindVertexArray(0)
        self.material = material
        self.texture = texture


class AvatarDrawer:
    """The GL side of one avatar in one context."""

    def __init__(self, model: SkinnedModel) -> None:
        self.model = model
        self.program = program(shaders.SKIN_VERTEX, shaders.SKIN_FRAGMENT)
        self.white = _texture(np.full((1, 1, 4), 255, dtype=np.uint8), (10497, 10497))
        textures: dict[tuple[int, tuple[int, int]], int] = {}
        parts = []
        for prim in model.primitives:
            m = model.materials[prim.material]
            tex = self.white
            if m.texture is not None:
                key = (m.texture, m.wrap)
                if key not in textures:
                    textures[key] = self._decoded(model, m)
                tex = textures[key]
            parts.append(_Part(prim, m, tex))
        # opaque first; blended ones after, so what they cover is already drawn
        self.parts = sorted(parts, key=lambda p: p.material.alpha_mode == "BLEND")
        ident = gl.GLuint()
        gl.glGenTextures(1, ctypes.byref(ident))
        self.joints = ident.value
        gl.glBindTexture(gl.GL_TEXTURE_2D, self.joints)
        for name in (gl.GL_TEXTURE_MIN_FILTER, gl.GL_TEXTURE_MAG_FILTER):
            gl.glTexParameteri(gl.GL_TEXTURE_2D, name, gl.GL_NEAREST)
        self.last_matrices: np.ndarray | None = None   # what the latest draw uploaded
        self.morphing = [p for p in self.parts if p.prim.morphs]
        self.last_weights: dict[str, float] = {}        # the expressions the positions carry
        self._eyes: tuple[Rig, Eyes | None] | None = None

    def eyes(self, rig: Rig) -> Eyes | None:
        """The drawn eyes for this avatar on ``rig`` (None when it blinks itself)."""
        if self._eyes is None or self._eyes[0] is not rig:
            self._eyes = (rig, model_eyes(self.model, rig))
        return self._eyes[1]

    def express(self, face: Face | None) -> None:
        """The face's expressions into the morphing primitives' positions."""
        weights = expression_weights(face)
        if weights == self.last_weights or not self.morphing:
            return
        for part in self.morphing:
            gl.glBindVertexArray(part.vao)
            part.buffers[0].upload(morphed_positions(part.prim, weights))
        gl.glBindVertexArray(0)
        self.last_weights = weights

    def _decoded(self, model: SkinnedModel, m: Material) -> int:
        """A texture of the material's image; white (its base colour alone)
        when the image cannot be decoded, said once in the log."""
        assert m.texture is not None
        try:
            rgba = decode_rgba(model.images[m.texture], f"{model.source}: image {m.texture}")
        except GltfDataError as err:
            log.warning("%s; drawing its material without the texture", err)
            return self.white
        return _texture(rgba, m.wrap)

    def upload(self, matrices: np.ndarray) -> None:
        """The skinning matrices (k, 4, 4) into the joint texture: row k, texel c
        holds column c (a GLSL mat4 is built from columns)."""
        cols = np.ascontiguousarray(np.asarray(matrices, dtype=np.float32).transpose(0, 2, 1))
        gl.glActiveTexture(gl.GL_TEXTURE1)
        gl.glBindTexture(gl.GL_TEXTURE_2D, self.joints)
        gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 4)
        gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGBA32F, 4, len(cols), 0, gl.GL_RGBA,
                        gl.GL_FLOAT, cols.ctypes.data)
        gl.glActiveTexture(gl.GL_TEXTURE0)
        self.last_matrices = cols.transpose(0, 2, 1)

    def draw(self, rig: Rig, pose: Pose, vp: tuple[float, ...],
             light: tuple[float, float, float], face: Face | None = None) -> None:
        self.express(face)
        self.upload(joint_matrices(self.model, rig, pose))
        p = self.program
        p.use()
        p["u_vp"], p["u_light"] = vp, light
        p["u_joints"], p["u_texture"] = 1, 0
        gl.glActiveTexture(gl.GL_TEXTURE1)
        gl.glBindTexture(gl.GL_TEXTURE_2D, self.joints)
        gl.glActiveTexture(gl.GL_TEXTURE0)
        gl.glFrontFace(gl.GL_CCW)        # glTF's front faces; C turns, never mirrors
        blending = False
        for part in self.parts:
            m = part.material
            if m.alpha_mode == "BLEND" and not blending:
                blending = True
                gl.glEnable(gl.GL_BLEND)
                gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
                gl.glDepthMask(gl.GL_FALSE)
            if m.double_sided:
                gl.glDisable(gl.GL_CULL_FACE)
            else:
                gl.glEnable(gl.GL_CULL_FACE)
                gl.glCullFace(gl.GL_BACK)
            p["u_base"], p["u_emissive"] = m.base_colour, m.emissive
            p["u_unlit"] = 1.0 if m.unlit else 0.0
            p["u_cutoff"] = m.alpha_cutoff if m.alpha_mode == "MASK" else -1.0
            p["u_opaque"] = 0.0 if m.alpha_mode == "BLEND" else 1.0
            gl.glBindTexture(gl.GL_TEXTURE_2D, part.texture)
            gl.glBindVertexArray(part.vao)
            gl.glDrawElements(gl.GL_TRIANGLES, part.count, gl.GL_UNSIGNED_INT, 0)
        gl.glDisable(gl.GL_CULL_FACE)
        if blending:
            gl.glDepthMask(gl.GL_TRUE)
            gl.glDisable(gl.GL_BLEND)
        gl.glBindVertexArray(0)
