"""The arm solve of ``live.body.ik`` for one frame, in plain floats.

Kept by hand for speed: one frame is two arms of 3-vectors, where each numpy
call costs 1-7 us of bookkeeping for a few flops, and ``_solve_arms`` makes
about a hundred of them; Python floats do the same sums for ~0.1 us each.
Only the swivel's way out (12 samples, for an arm near the chest) stays in
numpy. The maths is ``ik._solve_arms``'s, step for step, and
tests/test_ik.py checks the two agree (``test_batch_equals_frame_by_frame``
and ``test_one_frame_path_equals_the_vectorised_one``).
"""
from __future__ import annotations

import math

import numpy as np

from live.body import ik
from live.body.rotations import quat_multiply_one, quat_rotate_one

Vec = tuple[float, float, float]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _smooth(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def _clearance(c: ik._ArmConstants, i: int, e: Vec) -> float:
    """ik._clearance for one arm's elbow point e."""
    a = c.torso[i, 0]
    ab = c.torso[i, 1] - a
    ax, ay, az = float(a[0]), float(a[1]), float(a[2])
    bx, by, bz = float(ab[0]), float(ab[1]), float(ab[2])
    span = bx * bx + by * by + bz * bz
    best = math.inf
    for k in (1.0, 0.5):
        ex, ey, ez = e[0] * k - ax, e[1] * k - ay, e[2] * k - az
        t = min(max((ex * bx + ey * by + ez * bz) / span, 0.0), 1.0)
        best = min(best, math.sqrt((ex - bx * t) ** 2 + (ey - by * t) ** 2 + (ez - bz * t) ** 2))
    return best


def _swivel(c: ik._ArmConstants, i: int, n: Vec, w: float, axis: Vec, degenerate: bool,
            cos_alpha: float) -> float:
    """ik._swivel_angle for arm i."""
    p_ref: Vec = tuple(float(v) for v in c.p_ref[i])  # type: ignore[assignment]  # 3 floats
    cv = _cross(axis, p_ref)
    if degenerate:
        p = (-p_ref[0], -p_ref[1], -p_ref[2])
    else:
        ccv = _cross(axis, cv)
        p = (p_ref[0] + cv[0] + ccv[0] / w, p_ref[1] + cv[1] + ccv[1] / w,
             p_ref[2] + cv[2] + ccv[2] / w)
    pn = _dot(p, n)
    p = (p[0] - pn * n[0], p[1] - pn * n[1], p[2] - pn * n[2])
    size = max(math.sqrt(_dot(p, p)), ik._TINY)
    ref = (p[0] / size, p[1] / size, p[2] / size)
    a = float(c.upper[i])
    s_along = a * cos_alpha
    along = (s_along * n[0], s_along * n[1], s_along * n[2])
    rho = a * math.sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha))
    goal = c.need + ik.CLEAR_BAND
    natural = _clearance(c, i, (along[0] + rho * ref[0], along[1] + rho * ref[1],
                                along[2] + rho * ref[2]))
    if natural >= goal + 2.0 * ik.SOFT_M:
        return 0.0
    q = _cross(n, ref)
    mid = 0.5 * (c.torso[i, 0] + c.torso[i, 1])
    ax, az = along[0] - float(mid[0]), along[2] - float(mid[2])
    size = max(math.sqrt(ax * ax + az * az), ik._TINY)
    out = c.outward[i]
    away = (0.3 * ax / size + float(out[0]), float(out[1]), 0.3 * az / size + float(out[2]))
    an = _dot(away, n)
    away = (away[0] - an * n[0], away[1] - an * n[1], away[2] - an * n[2])
    turn = math.atan2(_dot(away, q), _dot(away, ref))
    # the way out's samples: numpy, as in ik._swivel_angle (one arm's rows)
    ang = turn * ik._SWIVEL_STEPS
    elbows = (np.asarray(along) + rho * (np.cos(ang)[:, None] * np.asarray(ref)
                                         + np.sin(ang)[:, None] * np.asarray(q)))
    gap = ik._clearance(c.torso[i, 0], c.torso[i, 1], elbows)
    least = float(np.mean(ik._smooth((goal + ik.SOFT_M - gap) / (2.0 * ik.SOFT_M))))
    fade = (_smooth((ik.WRAP_END - abs(turn)) / (ik.WRAP_END - ik.WRAP_START))
            * _smooth((n[2] - ik.FRONT_RAMP[0]) / (ik.FRONT_RAMP[1] - ik.FRONT_RAMP[0]))
            * _smooth((goal + 2.0 * ik.SOFT_M - natural) / ik.SOFT_M))
    return turn * least * fade


def solve_arms_one(c: ik._ArmConstants, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ik._solve_arms for one frame: reach (2, 3) -> shoulder, elbow (2, 4)."""
    shoulders, elbows = [], []
    for i in range(2):
        rx, ry, rz = (float(v) for v in reach[i])
        dist = math.sqrt(rx * rx + ry * ry + rz * rz)
        if dist > ik._TINY:
            n: Vec = (rx / dist, ry / dist, rz / dist)
        else:
            n = tuple(float(v) for v in c.rest_dir[i])  # type: ignore[assignment]  # 3 floats
        d = min(max(dist, float(c.d_min[i])), float(c.d_max[i]))
        a, b = float(c.upper[i]), float(c.fore[i])
        cos_alpha = min(max((a * a + d * d - b * b) / (2 * a * d), -1.0), 1.0)
        cos_flex = min(max((d * d - a * a - b * b) / (2 * a * b), -1.0), 1.0)
        ray: Vec = tuple(float(v) for v in c.ray[i])  # type: ignore[assignment]  # 3 floats
        w = 1.0 + _dot(n, ray)
        axis = _cross(ray, n)
        degenerate = w < ik._TINY
        cf, sf = math.sqrt(0.5 * (1 + cos_flex)), math.sqrt(0.5 * (1 - cos_flex))
        ca, sa = math.sqrt(0.5 * (1 + cos_alpha)), math.sqrt(0.5 * (1 - cos_alpha))
        cr, sr = float(c.rest_half[i, 0]), float(c.rest_half[i, 1])
        hinge = c.hinge[i]
        s_el = sf * cr - cf * sr
        elbows.append((float(hinge[0]) * s_el, float(hinge[1]) * s_el, float(hinge[2]) * s_el,
                       cf * cr + sf * sr))
        if degenerate:
            tq = tuple(float(v) for v in c.hinge_ref_q[i])
        else:
            tq = (axis[0], axis[1], axis[2], w)
        norm = math.sqrt(tq[0] ** 2 + tq[1] ** 2 + tq[2] ** 2 + tq[3] ** 2)
        transport = (tq[0] / norm, tq[1] / norm, tq[2] / norm, tq[3] / norm)
        h = c.hinge_ref[i]
        swing = (float(h[0]) * -sa, float(h[1]) * -sa, float(h[2]) * -sa, ca)
        half = 0.5 * _swivel(c, i, n, w, axis, degenerate, cos_alpha)
        sh = math.sin(half)
        turn = (n[0] * sh, n[1] * sh, n[2] * sh, math.cos(half))
        shoulder = quat_multiply_one(quat_multiply_one(turn, transport), swing)
        shoulders.append(quat_multiply_one(shoulder, c.frame_fix[i]))
    return np.array(shoulders), np.array(elbows)


def wrists_one(c: ik._ArmConstants, wrist_bend: float, shoulder_q: np.ndarray,
               elbow_q: np.ndarray, lead: np.ndarray) -> np.ndarray:
    """ik._wrists for one frame: (2, 4) local wrist rotations."""
    out = []
    for i in range(2):
        fore = quat_multiply_one(shoulder_q[i], elbow_q[i])
        u = quat_rotate_one(fore, c.fore_dir[i])
        lx, ly, lz = (float(v) for v in lead[i])
        lu = lx * u[0] + ly * u[1] + lz * u[2]
        across = (lx - lu * u[0], ly - lu * u[1], lz - lu * u[2])
        size = math.sqrt(_dot(across, across))
        angle = min(math.atan(size / float(c.hand[i])), wrist_bend)
        s = max(size, ik._TINY)
        ax = _cross(u, across)
        axis = (ax[0] / s, ax[1] / s, ax[2] / s)
        conj = (-fore[0], -fore[1], -fore[2], fore[3])
        local = quat_rotate_one(conj, axis)
        half = 0.5 * angle
        sh = math.sin(half)
        out.append((local[0] * sh, local[1] * sh, local[2] * sh, math.cos(half)))
    return np.array(out)
