"""Quaternion and Euler helpers, all (x, y, z, w) quaternions, H-Anim axes.

Vectorised over leading dims, except the ``_one`` forms: plain floats for a
single quaternion, where numpy's per-call overhead would dominate (the VMC
encoder folds the root into one bone per frame). Checked against
``scipy.spatial.transform.Rotation`` in tests/test_rotations.py.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

Floats = Sequence[float] | np.ndarray   # one quaternion or vector, as floats or an array


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) vectors, the same sums, without its axis
    bookkeeping: for the few vectors of one frame that costs ten times the
    arithmetic, and the IK takes a dozen cross products a frame. Four
    ``take``s of the cycled components beat three sliced products written
    into an empty array by 2x there (9 vs 20 us for (2, 3) on a loaded CI box)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a.take(_NEXT, -1) * b.take(_PREV, -1) - a.take(_PREV, -1) * b.take(_NEXT, -1)


_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])   # (y, z, x), (z, x, y)


def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) of rotation vectors (axis * angle, radians) (..., 3)."""
    v = np.asarray(v, dtype=float)
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(a/2)/a tends to 1/2 - a^2/48 at 0; the series keeps small angles exact.
    small = angle < 1e-6
    scale = np.where(small, 0.5 - angle * angle / 48.0,
                     np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([v * scale, np.cos(half)], axis=-1)


def quat_multiply_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b with the components on the first axis."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


def quat_rotate_rows(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by unit q: v + w t + u x t with t = 2 u x v (u the vector part)."""
    ux, uy, uz, w = q
    vx, vy, vz = v
    tx, ty, tz = 2 * (uy * vz - uz * vy), 2 * (uz * vx - ux * vz), 2 * (ux * vy - uy * vx)
    return np.stack([vx + w * tx + uy * tz - uz * ty,
                     vy + w * ty + uz * tx - ux * tz,
                     vz + w * tz + ux * ty - uy * tx])


# C with (a * b)_i = sum_jk C[i, j, k] a_j b_k: the product is bilinear.
_HAMILTON = quat_multiply_rows(np.eye(4)[:, :, None], np.eye(4)[:, None, :])
SMALL_ARRAY = 2048  # below this many numbers one einsum call beats sixteen array products


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b (apply b, then a), broadcasting over leading dims."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.size < SMALL_ARRAY and b.size < SMALL_ARRAY:
        return np.asarray(np.einsum("ijk,...j,...k->...i", _HAMILTON, a, b))
    return np.moveaxis(quat_multiply_rows(np.moveaxis(a, -1, 0), np.moveaxis(b, -1, 0)), 0, -1)


def quat_multiply_one(a: Floats, b: Floats) -> tuple[float, float, float, float]:
    """Hamilton product ``a * b`` of (x, y, z, w) quaternions (apply b, then a).
    Plain floats: for one quaternion this beats numpy's per-call overhead."""
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def quat_rotate_one(q: Floats, v: Floats) -> tuple[float, float, float]:
    """Rotate the vector ``v`` by the unit quaternion ``q`` (x, y, z, w)."""
    x, y, z, w = (float(c) for c in q)
    vx, vy, vz = (float(c) for c in v)
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def quat_to_euler_zxy(q: np.ndarray) -> np.ndarray:
    """(..., 4) x y z w quaternions -> (..., 3) degrees (x, y, z) with
    R = Rz(z) Rx(x) Ry(y), the order of BVH's ``Zrotation Xrotation Yrotation``."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r21 = 2.0 * (y * z + w * x)
    r20 = 2.0 * (x * z - w * y)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    r01 = 2.0 * (x * y - w * z)
    r11 = 1.0 - 2.0 * (x * x + z * z)
    ax = np.arcsin(np.clip(r21, -1.0, 1.0))
    ay = np.arctan2(-r20, r22)
    az = np.arctan2(-r01, r11)
    return np.asarray(np.degrees(np.stack([ax, ay, az], axis=-1)))
