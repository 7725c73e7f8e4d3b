"""``live.body.ik``'s solve for one frame, in plain floats.

Kept by hand for speed: one frame is two arms of 3-vectors, where each numpy
call costs 1-7 us of bookkeeping for a few flops, and the vectorised solve
makes well over a hundred of them; Python floats do the same sums for ~0.1 us
each. So everything a live frame needs is here: the arms, the elbow swivel
with its way out's 12 samples, the wrist bends, the spine's rotation vectors
and the (18, 4) rotation array, built with one numpy call at the end. The
rig's constants are read once into plain floats per side (``_side_floats``).

The maths is ``ik._solve_arms``'s, ``ik._swivel_angle``'s and
``ik._wrists``'s, step for step; only the way out's clearance is summed from
scalars projected once per arm (below, ``_least``) instead of 24 elbow
points. tests/test_ik.py checks the two paths agree to 1e-12
(``test_batch_equals_frame_by_frame`` and
``test_one_frame_path_equals_the_vectorised_one``), and tests/test_one_frame.py
that a live frame, hands bent, equals the offline render on every rig.
"""
from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain

import numpy as np

from live.body import ik
from live.body.rig import Rig

Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]
_IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _smooth(x: float) -> float:
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    return x * x * (3.0 - 2.0 * x)


def _qmul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b, as ``rotations.quat_multiply_one`` (floats in)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _qrot(q: Quat, v: Vec) -> Vec:
    """v turned by unit q, as ``rotations.quat_rotate_one`` (floats in)."""
    x, y, z, w = q
    vx, vy, vz = v
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@dataclass(frozen=True, slots=True)
class _Side:
    """One arm's ``ik._ArmConstants`` rows as plain floats."""

    base: Vec            # rest shoulder in the character frame (targets minus this: reach)
    ray: Vec
    upper: float
    fore: float
    d_min: float
    d_max: float
    rest_dir: Vec
    hinge: Vec
    hinge_ref: Vec
    frame_fix: Quat
    rest_cos: float
    rest_sin: float
    p_ref: Vec
    hinge_ref_q: Quat
    torso_a: Vec         # the torso axis' ends, shoulder-relative: a and b - a
    torso_ab: Vec
    span: float          # |b - a|^2
    mid_x: float         # the axis' middle (x, z)
    mid_z: float
    outward: Vec
    fore_dir: Vec
    hand: float
    joint: int           # the shoulder's index; elbow and wrist follow


_SIDE_CACHE: weakref.WeakKeyDictionary[ik._ArmConstants, tuple[_Side, _Side]] = \
    weakref.WeakKeyDictionary()
# per rig: both sides (their base in the character frame), the spine's joints,
# the rest root position and the rest rotations
_PoseFloats = tuple[tuple[_Side, _Side], tuple[int, int], Vec, list[Quat]]
_POSE_CACHE: weakref.WeakKeyDictionary[Rig, _PoseFloats] = weakref.WeakKeyDictionary()


def _vec(a: np.ndarray) -> Vec:
    return (float(a[0]), float(a[1]), float(a[2]))


def _quat(a: np.ndarray) -> Quat:
    return (float(a[0]), float(a[1]), float(a[2]), float(a[3]))


def _side_floats(c: ik._ArmConstants, base: np.ndarray | None = None) -> tuple[_Side, _Side]:
    """Both arms' constants as plain floats (read once per rig)."""
    cached = _SIDE_CACHE.get(c)
    if cached is not None:
        return cached
    sides = []
    for i in range(2):
        a, b = c.torso[i, 0], c.torso[i, 1]
        ab = b - a
        mid = 0.5 * (a + b)
        sides.append(_Side(
            base=_vec(c.shoulder[i] + (0.0 if base is None else base)), ray=_vec(c.ray[i]),
            upper=float(c.upper[i]), fore=float(c.fore[i]),
            d_min=float(c.d_min[i]), d_max=float(c.d_max[i]), rest_dir=_vec(c.rest_dir[i]),
            hinge=_vec(c.hinge[i]), hinge_ref=_vec(c.hinge_ref[i]), frame_fix=_quat(c.frame_fix[i]),
            rest_cos=float(c.rest_half[i, 0]), rest_sin=float(c.rest_half[i, 1]),
            p_ref=_vec(c.p_ref[i]), hinge_ref_q=_quat(c.hinge_ref_q[i]),
            torso_a=_vec(a), torso_ab=_vec(ab), span=float(ab @ ab),
            mid_x=float(mid[0]), mid_z=float(mid[2]), outward=_vec(c.outward[i]),
            fore_dir=_vec(c.fore_dir[i]), hand=float(c.hand[i]), joint=int(c.joints[i])))
    out = (sides[0], sides[1])
    if base is not None:
        return out
    _SIDE_CACHE[c] = out
    return out


def _clearance(s: _Side, e: Vec) -> float:
    """ik._clearance for one arm's elbow point e."""
    ax, ay, az = s.torso_a
    bx, by, bz = s.torso_ab
    span = s.span
    best = math.inf
    for k in (1.0, 0.5):
        ex, ey, ez = e[0] * k - ax, e[1] * k - ay, e[2] * k - az
        t = min(max((ex * bx + ey * by + ez * bz) / span, 0.0), 1.0)
        best = min(best, math.sqrt((ex - bx * t) ** 2 + (ey - by * t) ** 2 + (ez - bz * t) ** 2))
    return best


# The way out's samples (ik._SWIVEL_STEPS) as floats.
_STEPS = tuple(float(v) for v in ik._SWIVEL_STEPS)
_MEAN = 1.0 / len(_STEPS)


def _least(s: _Side, along: Vec, rho: float, ref: Vec, q: Vec, turn: float, goal: float) -> float:
    """The share of the way out along which the elbow is short of the goal
    (ik._swivel_angle's ``least``). The samples' elbows are
    along + rho (cos ang ref + sin ang q), ref and q unit and perpendicular
    to each other and to along, so |elbow|^2 = |along|^2 + rho^2 for all of
    them, and their projections on the torso axis and its end are sums of a
    few scalars projected once here: per sample a cosine, a sine and a few
    dozen flops for both points (the elbow, k = 1, and the upper arm's
    middle, k = 1/2), instead of 24 points' vector sums."""
    a, ab, span = s.torso_a, s.torso_ab, s.span
    al_ab, ref_ab, q_ab, a_ab = _dot(along, ab), _dot(ref, ab), _dot(q, ab), _dot(a, ab)
    al_a, ref_a, q_a = _dot(along, a), _dot(ref, a), _dot(q, a)
    e_e = _dot(along, along) + rho * rho
    aa = _dot(a, a)
    full = e_e + aa                      # |k e - a|^2 = k^2 e.e - 2 k e.a + a.a
    half = 0.25 * e_e + aa
    inv_soft2 = 1.0 / (2.0 * ik.SOFT_M)
    top = goal + ik.SOFT_M
    total = 0.0
    cos, sin, sqrt = math.cos, math.sin, math.sqrt
    for step in _STEPS:
        ang = turn * step
        cs, sn = rho * cos(ang), rho * sin(ang)
        e_ab = al_ab + cs * ref_ab + sn * q_ab         # elbow . ab
        e_a = al_a + cs * ref_a + sn * q_a             # elbow . a
        # the elbow (k = 1)
        along_k = e_ab - a_ab
        t = along_k / span
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        d2 = full - 2.0 * e_a - t * (2.0 * along_k - t * span)
        best = sqrt(d2) if d2 > 0.0 else 0.0
        # the upper arm's middle (k = 1/2)
        along_k = 0.5 * e_ab - a_ab
        t = along_k / span
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        d2 = half - e_a - t * (2.0 * along_k - t * span)
        gap = sqrt(d2) if d2 > 0.0 else 0.0
        if gap < best:
            best = gap
        x = (top - best) * inv_soft2
        if x >= 1.0:
            total += 1.0
        elif x > 0.0:
            total += x * x * (3.0 - 2.0 * x)
    return total * _MEAN


def _swivel(s: _Side, need: float, n: Vec, w: float, axis: Vec, degenerate: bool,
            cos_alpha: float) -> float:
    """ik._swivel_angle for one arm."""
    p_ref = s.p_ref
    if degenerate:
        p = (-p_ref[0], -p_ref[1], -p_ref[2])
    else:
        cv = _cross(axis, p_ref)
        ccv = _cross(axis, cv)
        p = (p_ref[0] + cv[0] + ccv[0] / w, p_ref[1] + cv[1] + ccv[1] / w,
             p_ref[2] + cv[2] + ccv[2] / w)
    pn = _dot(p, n)
    p = (p[0] - pn * n[0], p[1] - pn * n[1], p[2] - pn * n[2])
    size = max(math.sqrt(_dot(p, p)), ik._TINY)
    ref = (p[0] / size, p[1] / size, p[2] / size)
    a = s.upper
    s_along = a * cos_alpha
    along = (s_along * n[0], s_along * n[1], s_along * n[2])
    rho = a * math.sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha))
    goal = need + ik.CLEAR_BAND
    natural = _clearance(s, (along[0] + rho * ref[0], along[1] + rho * ref[1],
                             along[2] + rho * ref[2]))
    if natural >= goal + 2.0 * ik.SOFT_M:
        return 0.0
    fade_front = _smooth((n[2] - ik.FRONT_RAMP[0]) / (ik.FRONT_RAMP[1] - ik.FRONT_RAMP[0]))
    q = _cross(n, ref)
    ax, az = along[0] - s.mid_x, along[2] - s.mid_z
    size = max(math.sqrt(ax * ax + az * az), ik._TINY)
    out = s.outward
    away = (0.3 * ax / size + out[0], out[1], 0.3 * az / size + out[2])
    an = _dot(away, n)
    away = (away[0] - an * n[0], away[1] - an * n[1], away[2] - an * n[2])
    turn = math.atan2(_dot(away, q), _dot(away, ref))
    fade = (_smooth((ik.WRAP_END - abs(turn)) / (ik.WRAP_END - ik.WRAP_START)) * fade_front
            * _smooth((goal + 2.0 * ik.SOFT_M - natural) / ik.SOFT_M))
    if fade == 0.0:
        return 0.0          # turn * least * 0 (least is finite): skip the samples
    return turn * _least(s, along, rho, ref, q, turn, goal) * fade


def _arm(s: _Side, need: float, rx: float, ry: float, rz: float) -> tuple[Quat, Quat]:
    """ik._solve_arms for one arm: shoulder -> wrist (rx, ry, rz) -> shoulder, elbow."""
    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
    if dist > ik._TINY:
        n: Vec = (rx / dist, ry / dist, rz / dist)
    else:
        n = s.rest_dir
    d = min(max(dist, s.d_min), s.d_max)
    a, b = s.upper, s.fore
    cos_alpha = min(max((a * a + d * d - b * b) / (2 * a * d), -1.0), 1.0)
    cos_flex = min(max((d * d - a * a - b * b) / (2 * a * b), -1.0), 1.0)
    ray = s.ray
    w = 1.0 + _dot(n, ray)
    axis = _cross(ray, n)
    degenerate = w < ik._TINY
    cf, sf = math.sqrt(0.5 * (1 + cos_flex)), math.sqrt(0.5 * (1 - cos_flex))
    ca, sa = math.sqrt(0.5 * (1 + cos_alpha)), math.sqrt(0.5 * (1 - cos_alpha))
    cr, sr = s.rest_cos, s.rest_sin
    hinge = s.hinge
    s_el = sf * cr - cf * sr
    elbow = (hinge[0] * s_el, hinge[1] * s_el, hinge[2] * s_el, cf * cr + sf * sr)
    tq = s.hinge_ref_q if degenerate else (axis[0], axis[1], axis[2], w)
    norm = math.sqrt(tq[0] ** 2 + tq[1] ** 2 + tq[2] ** 2 + tq[3] ** 2)
    transport = (tq[0] / norm, tq[1] / norm, tq[2] / norm, tq[3] / norm)
    h = s.hinge_ref
    swing = (h[0] * -sa, h[1] * -sa, h[2] * -sa, ca)
    half = 0.5 * _swivel(s, need, n, w, axis, degenerate, cos_alpha)
    sh = math.sin(half)
    turn = (n[0] * sh, n[1] * sh, n[2] * sh, math.cos(half))
    shoulder = _qmul(_qmul(turn, transport), swing)
    return _qmul(shoulder, s.frame_fix), elbow


def _wrist(s: _Side, wrist_bend: float, shoulder: Quat, elbow: Quat, lead: Vec) -> Quat:
    """ik._wrists for one arm: the local wrist rotation."""
    fore = _qmul(shoulder, elbow)
    u = _qrot(fore, s.fore_dir)
    lx, ly, lz = lead
    lu = lx * u[0] + ly * u[1] + lz * u[2]
    across = (lx - lu * u[0], ly - lu * u[1], lz - lu * u[2])
    size = math.sqrt(_dot(across, across))
    angle = min(math.atan(size / s.hand), wrist_bend)
    scale = max(size, ik._TINY)
    ax = _cross(u, across)
    axis = (ax[0] / scale, ax[1] / scale, ax[2] / scale)
    local = _qrot((-fore[0], -fore[1], -fore[2], fore[3]), axis)
    half = 0.5 * angle
    sh = math.sin(half)
    return (local[0] * sh, local[1] * sh, local[2] * sh, math.cos(half))


def _rotvec_quat(x: float, y: float, z: float) -> Quat:
    """rotations.quat_from_rotvec for one rotation vector."""
    angle = math.sqrt(x * x + y * y + z * z)
    half = 0.5 * angle
    scale = 0.5 - angle * angle / 48.0 if angle < 1e-6 else math.sin(half) / angle
    return (x * scale, y * scale, z * scale, math.cos(half))


def solve_arms_one(c: ik._ArmConstants, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ik._solve_arms for one frame: reach (2, 3) -> shoulder, elbow (2, 4)."""
    sides = _side_floats(c)
    rows = reach.tolist()
    arms = [_arm(s, c.need, *r) for s, r in zip(sides, rows, strict=True)]
    return np.array([a[0] for a in arms]), np.array([a[1] for a in arms])


def wrists_one(c: ik._ArmConstants, wrist_bend: float, shoulder_q: np.ndarray,
               elbow_q: np.ndarray, lead: np.ndarray) -> np.ndarray:
    """ik._wrists for one frame: (2, 4) local wrist rotations."""
    sides = _side_floats(c)
    sq, eq, ld = shoulder_q.tolist(), elbow_q.tolist(), np.asarray(lead, dtype=float).tolist()
    return np.array([_wrist(sides[i], wrist_bend, tuple(sq[i]), tuple(eq[i]), tuple(ld[i]))
                     for i in range(2)])


def _pose_floats(rig: Rig, c: ik._ArmConstants) -> _PoseFloats:
    """Per rig: both sides (their base the rest shoulder in the character frame),
    the spine's joints, the root's rest position and the rest rotations."""
    cached = _POSE_CACHE.get(rig)
    if cached is None:
        cached = (_side_floats(c, base=rig.offsets[0]), c.spine, _vec(rig.offsets[0]),
                  [_IDENTITY] * len(rig))
        _POSE_CACHE[rig] = cached
    return cached


def solve_pose_one(rig: Rig, c: ik._ArmConstants, right: np.ndarray, left: np.ndarray,
                   torso: np.ndarray, head: np.ndarray,
                   hands: np.ndarray | None) -> tuple[np.ndarray, tuple[float, float, float]]:
    """ik.solve_pose for one frame of (3,) targets: the (n, 4) local rotations
    and the rest root position."""
    return solve_pose_floats(rig, c, right.tolist(), left.tolist(), torso.tolist(), head.tolist(),
                             None if hands is None else hands.tolist())


def solve_pose_floats(rig: Rig, c: ik._ArmConstants, right: Sequence[float], left: Sequence[float],
                      torso: Sequence[float], head: Sequence[float], hands: Sequence[Vec] | None
                      ) -> tuple[np.ndarray, tuple[float, float, float]]:
    """``solve_pose_one`` on plain floats (x, y, z each; ``hands`` the two
    leads), as the plan samples them (MotionPlan.sample_rows): a frame's
    targets need not become arrays only to become floats again."""
    sides, (vl5, skull), root, rest = _pose_floats(rig, c)
    rot = list(rest)
    rot[vl5] = _rotvec_quat(*torso)
    rot[skull] = _rotvec_quat(*head)
    for s, target in zip(sides, (right, left), strict=True):
        bx, by, bz = s.base
        shoulder, elbow = _arm(s, c.need, target[0] - bx, target[1] - by, target[2] - bz)
        rot[s.joint], rot[s.joint + 1] = shoulder, elbow
        if hands is not None:
            lead = hands[0] if s is sides[0] else hands[1]
            rot[s.joint + 2] = _wrist(s, rig.wrist_bend, shoulder, elbow, lead)
    # fromiter over the flattened rows: the same floats as np.array, faster
    return np.fromiter(chain.from_iterable(rot), float, 4 * len(rot)).reshape(-1, 4), root
