"""Quaternion and Euler helpers, all (x, y, z, w) quaternions, H-Anim axes.

The products are written once, as compiled scalar functions (``mul``,
``rotate``, ``from_rotvec``) that the body's kernels call per joint
(live/body/ik.py, live/body/rig.py); the array forms run the same functions
over every row. Checked against ``scipy.spatial.transform.Rotation`` in
tests/test_rotations.py.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from live.jit import inline_kernel, kernel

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


@inline_kernel
def mul(a: Floats, b: Floats) -> tuple[float, float, float, float]:
    """Hamilton product ``a * b`` of (x, y, z, w) quaternions (apply b, then a)."""
    ax, ay, az, aw = a[0], a[1], a[2], a[3]
    bx, by, bz, bw = b[0], b[1], b[2], b[3]
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


@inline_kernel
def rotate(q: Floats, v: Floats) -> tuple[float, float, float]:
    """``v`` turned by the unit quaternion ``q``: v + w t + u x t with t = 2 u x v."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    vx, vy, vz = v[0], v[1], v[2]
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@inline_kernel
def from_rotvec(x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """The quaternion of a rotation vector (axis * angle, radians)."""
    angle = math.sqrt(x * x + y * y + z * z)
    half = 0.5 * angle
    # sin(a/2)/a tends to 1/2 - a^2/48 at 0; the series keeps small angles exact.
    scale = 0.5 - angle * angle / 48.0 if angle < 1e-6 else math.sin(half) / angle
    return (x * scale, y * scale, z * scale, math.cos(half))


@kernel
def _mul_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = mul(a[i], b[i])


@kernel
def _rotate_rows(q: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = rotate(q[i], v[i])


@kernel
def _rotvec_rows(v: np.ndarray, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = from_rotvec(v[i, 0], v[i, 1], v[i, 2])


def _rows(fn: Any, a: np.ndarray, b: np.ndarray, width: int) -> np.ndarray:
    """``fn`` over the rows of ``a`` and ``b``, their leading dims broadcast."""
    lead = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    out = np.empty(lead + (width,))
    fn(np.ascontiguousarray(np.broadcast_to(a, lead + a.shape[-1:])).reshape(-1, a.shape[-1]),
       np.ascontiguousarray(np.broadcast_to(b, lead + b.shape[-1:])).reshape(-1, b.shape[-1]),
       out.reshape(-1, width))
    return out


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b (apply b, then a), broadcasting over leading dims."""
    return _rows(_mul_rows, np.asarray(a, dtype=float), np.asarray(b, dtype=float), 4)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) turned by unit quaternions q (..., 4), broadcasting."""
    return _rows(_rotate_rows, np.asarray(q, dtype=float), np.asarray(v, dtype=float), 3)


def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) of rotation vectors (axis * angle, radians) (..., 3)."""
    v = np.ascontiguousarray(v, dtype=float)
    out = np.empty(v.shape[:-1] + (4,))
    _rotvec_rows(v.reshape(-1, 3), out.reshape(-1, 4))
    return out


def quat_multiply_one(a: Floats, b: Floats) -> tuple[float, float, float, float]:
    """``mul`` of one pair given as floats or arrays."""
    return mul(tuple(float(v) for v in a), tuple(float(v) for v in b))


def quat_rotate_one(q: Floats, v: Floats) -> tuple[float, float, float]:
    """``rotate`` of one vector given as floats or arrays."""
    return rotate(tuple(float(c) for c in q), tuple(float(c) for c in v))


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
