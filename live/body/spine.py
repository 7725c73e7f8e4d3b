"""The spine's bend spread over an avatar's Chest and UpperChest.

The LOA1 rig bends its whole back at one joint, vl5 (VRM's Spine). A VRM
avatar has one or two more spine bones above it; the stream and the drawn
avatar give each of the ``n`` bones (Spine and those above it that carry
the head and both arms: ``AvatarRig.vmc_spine_shares``) an equal share
``s = q^(1/n)`` of vl5's rotation ``q``, so their composition is ``q``:
the chest, head and arms end up turned exactly as the rig turns them, and
the back curves instead of folding at one point.

What moves: the bend's pivot is no longer only at Spine, so everything the
top spine bone carries (neck, head, shoulders, arms) is displaced by one
vector ``shift`` from where the rig's forward kinematics puts it:
``sum_i (W_i - W_top) (r_{i+1} - r_i)`` over the chain (``W_i`` the bones'
world rotations, ``r_i`` their rest positions). For bends the size of a
conductor's sway (a few degrees) that is a millimetre or two
(tests/test_spine.py measures the demo's); it grows with the bend's angle
and the chest's length.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from live.body.rig import FK, Pose, Rig, forward_kinematics
from live.body.rotations import Floats, quat_multiply, quat_rotate
from live.jit import inline_kernel, kernel


@inline_kernel
def share_one(q: Floats, n: int) -> tuple[float, float, float, float]:
    """The rotation whose ``n``-th power is the unit quaternion ``q``: the same
    axis, the angle over ``n`` (the shorter way round)."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s <= 1e-12:
        return (0.0, 0.0, 0.0, 1.0)
    half = math.atan2(s, w) / n
    k = math.sin(half) / s
    return (x * k, y * k, z * k, math.cos(half))


@kernel
def _share_rows(q: np.ndarray, n: int, out: np.ndarray) -> None:
    for i in range(q.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = share_one(q[i], n)


def share(q: np.ndarray, n: int) -> np.ndarray:
    """``share_one`` of each quaternion (..., 4)."""
    q = np.ascontiguousarray(q, dtype=float)
    out = np.empty(q.shape)
    _share_rows(q.reshape(-1, 4), n, out.reshape(-1, 4))
    return out


@lru_cache(maxsize=16)
def spine_points(rig: Rig) -> np.ndarray:
    """Rest positions (n, 3) of the sharing spine bones, bottom up (Spine
    first), from the rig's own offsets; (1, 3) when the avatar has none
    above Spine, or the rig is not an avatar's. Kept per rig (rigs are
    immutable): the view asks every frame."""
    names = tuple(getattr(rig, "vmc_spine_shares", ()))
    offsets = dict(getattr(rig, "vmc_extra_bones", ()))
    points = [rig.rest_positions[rig.index("vl5")]]
    for bone in names:
        points.append(points[-1] + np.asarray(offsets[bone], dtype=float))
    out = np.asarray(points)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def carried_joints(rig: Rig) -> np.ndarray:
    """Indices of the rig's joints the top spine bone carries: vl5's descendants."""
    vl5 = rig.index("vl5")
    out = []
    for j in range(len(rig)):
        p = rig.parents[j]
        while p >= 0 and p != vl5:
            p = rig.parents[p]
        if p == vl5:
            out.append(j)
    idx = np.asarray(out, dtype=np.intp)
    idx.setflags(write=False)
    return idx


def spread(rig: Rig, pose: Pose, fk: FK | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The spine chain of one pose or a stack: world rotations (..., n, 4) and
    positions (..., n, 3) of its bones, and the ``shift`` (..., 3) of
    everything above it from the rig's forward kinematics (module doc)."""
    fk = fk if fk is not None else forward_kinematics(rig, pose)
    points = spine_points(rig)
    n = len(points)
    vl5, below = rig.index("vl5"), rig.parents[rig.index("vl5")]
    step = share(pose.rotations[..., vl5, :], n)
    lead = step.shape[:-1]
    rots = np.empty(lead + (n, 4))
    pos = np.empty(lead + (n, 3))
    pos[..., 0, :] = fk.positions[..., vl5, :]
    world = fk.rotations[..., below, :]
    for i in range(n):
        world = quat_multiply(world, step)
        rots[..., i, :] = world
        if i + 1 < n:
            pos[..., i + 1, :] = pos[..., i, :] + quat_rotate(world, points[i + 1] - points[i])
    reach = quat_rotate(fk.rotations[..., vl5, :], points[-1] - points[0])
    shift = pos[..., -1, :] - fk.positions[..., vl5, :] - reach
    return rots, pos, shift
