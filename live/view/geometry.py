"""Meshes and per-frame instance data for the view, as numpy arrays (no GL).

The body is drawn as instanced solids: a unit cylinder (a cone frustum once
its two end radii differ) per limb and a unit sphere at each limb end, which
together read as tapered capsules. ``LIMBS`` is the table of limbs; points
are joint names, ``NAME.end`` for a leaf's end site, or ``chest`` (between
the shoulders). Radii are for a 1.75 m adult and scale with the rig.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from live.body.rig import FK, Rig

REFERENCE_HEIGHT = 1.75   # metres; LIMBS radii are for this height

# (from, to, radius at from, radius at to, part); parts pick the colour.
LIMBS: tuple[tuple[str, str, float, float, str], ...] = (
    ("sacroiliac", "vl5", 0.115, 0.12, "body"),
    ("vl5", "chest", 0.12, 0.135, "body"),
    ("chest", "skullbase", 0.05, 0.045, "body"),
    ("l_shoulder", "r_shoulder", 0.06, 0.06, "body"),
    ("l_hip", "r_hip", 0.085, 0.085, "body"),
    ("l_hip", "l_knee", 0.075, 0.055, "legs"),
    ("l_knee", "l_ankle", 0.055, 0.042, "legs"),
    ("l_ankle", "l_midtarsal", 0.042, 0.036, "legs"),
    ("l_midtarsal", "l_midtarsal.end", 0.036, 0.028, "legs"),
    ("r_hip", "r_knee", 0.075, 0.055, "legs"),
    ("r_knee", "r_ankle", 0.055, 0.042, "legs"),
    ("r_ankle", "r_midtarsal", 0.042, 0.036, "legs"),
    ("r_midtarsal", "r_midtarsal.end", 0.036, 0.028, "legs"),
    ("l_shoulder", "l_elbow", 0.052, 0.044, "left"),
    ("l_elbow", "l_wrist", 0.044, 0.034, "left"),
    ("l_wrist", "l_wrist.end", 0.038, 0.03, "left"),
    ("r_shoulder", "r_elbow", 0.052, 0.044, "right"),
    ("r_elbow", "r_wrist", 0.044, 0.034, "right"),
    ("r_wrist", "r_wrist.end", 0.038, 0.03, "right"),
)
# With fingers (LOA2), each hand is a palm (wrist to the middle knuckle) and
# thin digits instead of the one paddle to the fingertip.
FINGER_RADIUS = 0.0085


def _hand_limbs() -> tuple[tuple[str, str, float, float, str], ...]:
    out = []
    for s, part in (("l", "left"), ("r", "right")):
        out.append((f"{s}_wrist", f"{s}_middle1", 0.036, 0.03, part))
        for d in ("thumb", "index", "middle", "ring", "pinky"):
            chain = [f"{s}_wrist" if d == "thumb" else f"{s}_{d}1", *(f"{s}_{d}{k}" for k in
                     ((1, 2, 3) if d == "thumb" else (2, 3))), f"{s}_{d}3.end"]
            r = FINGER_RADIUS * (1.15 if d == "thumb" else 1.0)
            out += [(a, b, r, 0.9 * r, part) for a, b in zip(chain, chain[1:], strict=False)]
    return tuple(out)


FINGER_LIMBS = _hand_limbs()
LIMBS_WITH_FINGERS = tuple(limb for limb in LIMBS if not limb[1].endswith("_wrist.end")) \
    + FINGER_LIMBS


def limbs_of(rig: Rig) -> tuple[tuple[str, str, float, float, str], ...]:
    """The limbs drawn for ``rig``: LIMBS, with fingers when it has them."""
    return LIMBS_WITH_FINGERS if rig.has_fingers else LIMBS


# The head: a sphere this far from skullbase towards the head top, of this radius.
HEAD_CENTRE = 0.55
HEAD_RADIUS = 0.105
PARTS = ("body", "legs", "left", "right", "head")


class Mesh(NamedTuple):
    vertices: np.ndarray    # (v, 3) float32
    indices: np.ndarray     # (t * 3,) uint32


class BodyInstances(NamedTuple):
    limbs: np.ndarray       # (k, 11) float32: a xyz, b xyz, radius a, radius b, rgb
    spheres: np.ndarray     # (s, 7) float32: centre xyz, radius, rgb (joints)
    head: np.ndarray        # (1, 7) the same for the head, drawn with a finer mesh


def unit_sphere(stacks: int = 8, slices: int = 12) -> Mesh:
    """A UV sphere of radius 1 (its positions are its normals)."""
    theta = np.linspace(0.0, math.pi, stacks + 1)
    phi = np.linspace(0.0, 2.0 * math.pi, slices + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    verts = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1)
    idx = []
    row = slices + 1
    for i in range(stacks):
        for j in range(slices):
            a, b = i * row + j, (i + 1) * row + j
            idx += [a, a + 1, b, a + 1, b + 1, b]
    return Mesh(verts.reshape(-1, 3).astype(np.float32), np.asarray(idx, dtype=np.uint32))


def unit_cylinder(slices: int = 16) -> Mesh:
    """An open cylinder around +Z from z=0 to z=1 with radius 1: (cos, sin, z)."""
    phi = np.linspace(0.0, 2.0 * math.pi, slices + 1)
    ring = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    verts = np.concatenate([np.c_[ring, np.zeros(len(ring))], np.c_[ring, np.ones(len(ring))]])
    n = len(ring)
    idx = []
    for j in range(slices):
        idx += [j, j + 1, n + j, j + 1, n + j + 1, n + j]
    return Mesh(verts.astype(np.float32), np.asarray(idx, dtype=np.uint32))


def floor_tiles(extent: float, tile: float) -> np.ndarray:
    """A checkerboard (6 vertices per tile, GL_TRIANGLES) covering
    [-extent, extent]^2 on y = 0: rows of (x, z, parity). Colour and fade are
    worked out per vertex, which keeps the fragment shader trivial: a
    software renderer's cost is per pixel, and the floor fills half the screen."""
    n = max(1, int(math.ceil(extent / tile)))
    edges = np.arange(-n, n + 1) * tile
    i, j = np.meshgrid(np.arange(2 * n), np.arange(2 * n), indexing="ij")
    x0, z0 = edges[i].ravel(), edges[j].ravel()
    x1, z1 = x0 + tile, z0 + tile
    parity = ((i + j) % 2).ravel().astype(float)
    corners = [(x0, z0), (x1, z0), (x1, z1), (x0, z0), (x1, z1), (x0, z1)]
    out = np.stack([np.stack([cx, cz, parity], axis=-1) for cx, cz in corners], axis=1)
    return out.reshape(-1, 3).astype(np.float32)


def ring_strip(segments: int = 72) -> np.ndarray:
    """A unit annulus as a triangle strip: rows of (cos, sin, side -1/+1)."""
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    out = np.empty((segments + 1, 2, 3), dtype=np.float32)
    for s, side in enumerate((-1.0, 1.0)):
        out[:, s, 0], out[:, s, 1], out[:, s, 2] = np.cos(a), np.sin(a), side
    return out.reshape(-1, 3)


def named_points(rig: Rig, fk: FK) -> dict[str, np.ndarray]:
    """World positions of every joint, every leaf's end site, and ``chest``."""
    pos = fk.positions
    out = {name: pos[i] for i, name in enumerate(rig.joints)}
    leaves = [i for i, e in enumerate(rig.end_sites) if e is not None]
    if leaves:
        mats = Rotation.from_quat(fk.rotations[leaves]).as_matrix()
        tips = np.asarray([rig.end_sites[i] for i in leaves], dtype=float)
        ends = pos[leaves] + np.einsum("kij,kj->ki", mats, tips)
        for k, i in enumerate(leaves):
            out[f"{rig.joints[i]}.end"] = ends[k]
    out["chest"] = 0.5 * (out["l_shoulder"] + out["r_shoulder"])
    return out


def _joint_spheres(limbs: tuple[tuple[str, str, float, float, str], ...]
                   ) -> tuple[tuple[str, float, str], ...]:
    """One sphere per limb end point: the largest radius that meets there
    (and that limb's part), so shared joints are drawn once, not twice."""
    best: dict[str, tuple[float, str]] = {}
    for a, b, ra, rb, part in limbs:
        for name, r in ((a, ra), (b, rb)):
            if name not in best or r > best[name][0]:
                best[name] = (r, part)
    return tuple((name, r, part) for name, (r, part) in best.items())


JOINT_SPHERES = _joint_spheres(LIMBS)
# with fingers: their knuckles, and no ball where the paddle hand ended
SPHERES_WITH_FINGERS = _joint_spheres(LIMBS_WITH_FINGERS)


def body_instances(rig: Rig, fk: FK, colours: dict[str, tuple[float, float, float]]
                   ) -> BodyInstances:
    """Limb frusta, joint spheres and the head of one posed frame, for upload."""
    pts = named_points(rig, fk)
    scale = rig.height / REFERENCE_HEIGHT
    table = limbs_of(rig)
    limbs = np.empty((len(table), 11), dtype=np.float32)
    for k, (a, b, ra, rb, part) in enumerate(table):
        limbs[k, 0:3], limbs[k, 3:6] = pts[a], pts[b]
        limbs[k, 6], limbs[k, 7] = ra * scale, rb * scale
        limbs[k, 8:11] = colours[part]
    joints = SPHERES_WITH_FINGERS if rig.has_fingers else JOINT_SPHERES
    spheres = np.empty((len(joints), 7), dtype=np.float32)
    for k, (name, r, part) in enumerate(joints):
        spheres[k, 0:3], spheres[k, 3], spheres[k, 4:7] = pts[name], r * scale, colours[part]
    base = pts["skullbase"]
    top = pts.get("skullbase.end", base + np.array([0.0, 0.14 * scale, 0.0]))
    head = np.empty((1, 7), dtype=np.float32)
    head[0, 0:3] = base + HEAD_CENTRE * (top - base)
    head[0, 3] = HEAD_RADIUS * scale
    head[0, 4:7] = colours["head"]
    return BodyInstances(limbs, spheres, head)


def ribbon(pts: np.ndarray, alpha_from: float, alpha_to: float) -> np.ndarray:
    """Vertices (2k, 11) of a screen-facing strip through ``pts`` (k, 3): each
    point twice (sides -1, +1) with its neighbours, so the vertex shader can
    widen the line in pixels; alpha runs linearly along the strip."""
    k = len(pts)
    if k < 2:
        return np.zeros((0, 11), dtype=np.float32)
    p = np.asarray(pts, dtype=np.float32)
    prev = np.concatenate([p[:1], p[:-1]])
    nxt = np.concatenate([p[1:], p[-1:]])
    alpha = np.linspace(alpha_from, alpha_to, k, dtype=np.float32)
    out = np.empty((k, 2, 11), dtype=np.float32)
    for s, side in enumerate((-1.0, 1.0)):
        out[:, s, 0:3], out[:, s, 3:6], out[:, s, 6:9] = p, prev, nxt
        out[:, s, 9], out[:, s, 10] = side, alpha
    return out.reshape(-1, 11)


def marker_instances(pts: np.ndarray, radius: float, colour: tuple[float, float, float]
                     ) -> np.ndarray:
    """Sphere instances (k, 7) for marker points (segment boundaries)."""
    out = np.empty((len(pts), 7), dtype=np.float32)
    out[:, 0:3], out[:, 3], out[:, 4:7] = pts, radius, colour
    return out


# --- drawn eyes ------------------------------------------------------------------
#
# A head without a face of its own (the capsule figure's sphere, an avatar
# whose VRM has no Blink expression) gets two dark flattened ellipsoids on
# its front, whose height follows the blink weight: a blink is seen on every rig.

EYE_SPREAD = 0.33          # each eye this share of the head's radius from the middle ...
EYE_RAISE = 0.08           # ... this share above the head's centre
EYE_HALF = (0.13, 0.17, 0.05)   # half width, half height, half depth, per head radius
EYE_SHUT = 0.12            # a shut eye keeps this share of its height: a dark line


class Eyes(NamedTuple):
    """Where the eyes sit on a head at rest (the T-pose, character frame)."""

    centres: np.ndarray    # (2, 3) left, right
    half: np.ndarray       # (3,) half width, height, depth, metres
    head: int              # the rig joint that carries them
    head_rest: np.ndarray  # (3,) its rest position


def capsule_eyes(rig: Rig, fk_rest: FK) -> Eyes:
    """The eyes on the capsule figure's head sphere (``body_instances``)."""
    pts = named_points(rig, fk_rest)
    scale = rig.height / REFERENCE_HEIGHT
    base = pts["skullbase"]
    top = pts.get("skullbase.end", base + np.array([0.0, 0.14 * scale, 0.0]))
    centre = base + HEAD_CENTRE * (top - base)
    r = HEAD_RADIUS * scale
    x, y = EYE_SPREAD * r, EYE_RAISE * r
    z = math.sqrt(r * r - x * x - y * y)
    centres = centre + np.array([[x, y, z], [-x, y, z]])
    return Eyes(centres, np.asarray(EYE_HALF) * r, rig.index("skullbase"), base.copy())


def head_front_eyes(points: np.ndarray, rig: Rig, fk_rest: FK) -> Eyes | None:
    """The eyes on a mesh head: ``points`` (k, 3) its vertices at rest
    (character frame); at 0.45 of its height, on its front surface. None for
    fewer than a handful of points."""
    if len(points) < 8:
        return None
    lo, hi = points.min(axis=0), points.max(axis=0)
    r = 0.5 * (hi[0] - lo[0])
    mid_x, y = 0.5 * (lo[0] + hi[0]), lo[1] + 0.45 * (hi[1] - lo[1])
    centres = []
    for side in (1.0, -1.0):
        x = mid_x + side * EYE_SPREAD * r
        near = (np.abs(points[:, 0] - x) < 0.3 * r) & (np.abs(points[:, 1] - y) < 0.3 * r)
        z = float(points[near, 2].max()) if near.any() else float(hi[2])
        centres.append((x, y, z))
    head = rig.index("skullbase")
    return Eyes(np.asarray(centres), np.asarray(EYE_HALF) * r, head,
                fk_rest.positions[head].copy())


def eye_instances(eyes: Eyes, fk: FK, blink: float, colour: tuple[float, float, float]
                  ) -> np.ndarray:
    """Ellipsoid instances (2, 15) of the eyes in a posed frame: centre, then
    the half axes right, up, forward (turned with the head), then the colour;
    the up axis shrinks toward ``EYE_SHUT`` as ``blink`` goes to 1."""
    turn = Rotation.from_quat(fk.rotations[eyes.head]).as_matrix()
    where = fk.positions[eyes.head] + (eyes.centres - eyes.head_rest) @ turn.T
    opening = EYE_SHUT + (1.0 - EYE_SHUT) * (1.0 - min(1.0, max(0.0, blink)))
    half = eyes.half * np.array([1.0, opening, 1.0])
    out = np.empty((2, 15), dtype=np.float32)
    out[:, 0:3] = where
    for k in range(3):
        out[:, 3 + 3 * k:6 + 3 * k] = turn[:, k] * half[k]
    out[:, 12:15] = colour
    return out
