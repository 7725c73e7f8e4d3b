"""Inverse kinematics (docs/DESIGN.md §5.2): body targets -> a Pose.

One compiled solve serves one frame (the live frame thread) and every frame
of a render (a loop over frames): ``_solve`` below, on a table of per-rig
constants (``_constants``), so the live pose equals the offline one by
construction.

Arms: analytic two-bone IK per side (shoulder, elbow, wrist). The law of
cosines gives the elbow flexion; the elbow's swivel about the shoulder-wrist
line comes from a fixed, smooth direction field (below), so it is continuous
as the target moves; all humeral twist sits in the shoulder and the elbow is
a pure hinge. Elbow flexion stays inside the rig's limits (never
hyperextended): a target beyond reach, or too close to the shoulder, is
moved along the shoulder ray to the nearest reachable distance, never NaN.
The hand stays in line with the forearm (identity wrist); legs stay at rest.

Wrist targets are rest-pose character-frame points carried along by the
spine (vl5) rotation, so the arm is solved in vl5's rest frame and a target
reachable from the rest shoulder stays reachable whatever the torso does.
The character frame rides on the root: moving ``root_position`` moves the
targets with the body. ``torso`` and ``head`` are rotation vectors (axis *
angle, radians) applied at vl5 and at skullbase (local, in vl5's frame).

The elbow direction field. Seen from the shoulder, the elbow leans off the
shoulder-wrist line toward p(n), n the unit direction to the target. p is
a reference direction carried to n by the minimal rotation from a reference
ray: smooth everywhere except straight above the shoulder and a little
behind and inward (``_SINGULAR``), where no hand of this planner goes (a tangent field
on a sphere must vanish somewhere). The reference is fixed so that the rest
target gives the T-pose exactly (elbow back, forearm hinged to the front);
elsewhere the elbow hangs down and slightly outward for targets in front,
back and slightly out for targets below, and down-back across the body.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, Rig
from live.body.rotations import from_rotvec, mul, rotate
from live.jit import kernel

Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]
_SIDES = ("right", "left")   # the order of the two arms below
_OUTWARD = {"right": -1.0, "left": 1.0}   # sign of x away from the body's midline
# Where the elbow field is singular, as (inward, up, back) from the shoulder:
# overhead, behind the head and toward the other side. Tuned by eye and by
# keeping elbows of front targets out of the chest (tests/test_ik.py).
_SINGULAR = (0.3, 1.0, 0.4)
_TINY = 1e-9
# The swivel's contact check: the elbow keeps ELBOW_MARGIN clear of the torso
# capsule; the least turn aims CLEAR_BAND beyond that, give or take SOFT_M.
ELBOW_MARGIN = 0.015
CLEAR_BAND = 0.015
SOFT_M = 0.01     # metres of clearance each sample of the way out is eased over
WRAP_START, WRAP_END = 2.0, 2.8   # radians of turn over which it fades out (see _swivel)
FRONT_RAMP = (0.1, 0.4)           # forward share of the target direction: no turn .. full turn
SWIVEL_STEPS = 12                 # samples of the swivel's way out (mid-points of equal shares)


@dataclass(frozen=True, slots=True)
class BodyTargets:
    """What the planner asks of the body, each (..., 3) with matching leading dims:
    wrist points in the rest character frame, ``torso`` and ``head`` rotation vectors."""

    right_wrist: np.ndarray
    left_wrist: np.ndarray
    torso: np.ndarray
    head: np.ndarray
    # (..., 2, 3) right, left: where each hand's motion would carry it (m; the
    # follow-through): the hand bends toward it off the forearm's line. None: straight.
    hands: np.ndarray | None = None


# --- per-rig constants: one row of floats per arm ----------------------------
# Column layout of a row (``_Arms.sides``); the kernels read it by these offsets.
BASE, RAY, UPPER, FORE, D_MIN, D_MAX, REST_DIR = 0, 3, 6, 7, 8, 9, 10
HINGE, HINGE_REF, FIX, REST_COS, REST_SIN, P_REF, HINGE_REF_Q = 13, 16, 19, 23, 24, 25, 28
TORSO_A, TORSO_AB, SPAN, MID_X, MID_Z, OUT, FORE_DIR, HAND, NEED = \
    32, 35, 38, 39, 40, 41, 44, 47, 48
_WIDTH = 49


@dataclass(frozen=True, eq=False)
class _Arms:
    """A rig's IK constants: ``sides`` (2, _WIDTH) right and left, laid out as
    the column offsets above; ``joints`` the right and left shoulders, vl5 and
    skullbase (each elbow and wrist follow their shoulder, as in LOA1)."""

    sides: np.ndarray
    joints: np.ndarray
    wrist_bend: float
    reach: tuple[tuple[float, float], tuple[float, float]]   # (d_min, d_max) right, left


_CACHE: weakref.WeakKeyDictionary[Rig, _Arms] = weakref.WeakKeyDictionary()


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _transport(a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by the minimal rotation taking unit a to unit b."""
    c = np.cross(a, b)
    cv = np.cross(c, v)
    return np.asarray(v + cv + np.cross(c, cv) / (1.0 + a @ b))


def _constants(rig: Rig) -> _Arms:
    """The rig's arm constants, worked out once per rig."""
    cached = _CACHE.get(rig)
    if cached is not None:
        return cached
    lo, hi = rig.elbow_flexion
    p = rig.rest_positions
    chest = 0.5 * (p[rig.index("r_shoulder")] + p[rig.index("l_shoulder")])
    need = rig.volume.torso_radius + rig.volume.upper_arm_radius + ELBOW_MARGIN
    rows, joints = [], []
    for side in _SIDES:
        inward, up, back = _SINGULAR
        u_ref = -_unit(np.array([-inward * _OUTWARD[side], up, -back]))
        sh, el, wr = rig.joint(side, "shoulder"), rig.joint(side, "elbow"), rig.joint(side, "wrist")
        if el != sh + 1 or wr != sh + 2:
            raise AssertionError("LOA1 order puts each elbow and wrist right after its shoulder")
        off_u, off_f = rig.offsets[el], rig.offsets[wr]
        a, b = float(np.linalg.norm(off_u)), float(np.linalg.norm(off_f))
        u0, v0 = off_u / a, off_f / b
        n0 = _unit(off_u + off_f)
        bend = np.cross(u0, v0)
        if np.linalg.norm(bend) > 1e-6:
            # A bent rest arm: the elbow leans off the shoulder-wrist line toward u0.
            p0 = _unit(u0 - (u0 @ n0) * n0)
            rest_flex = math.atan2(float(np.linalg.norm(bend)), float(u0 @ v0))
        else:
            # A straight (T-pose) arm: elbow back, so the forearm hinges to the front.
            behind = np.array([0.0, 0.0, -1.0])
            p0 = _unit(behind - (behind @ n0) * n0)
            rest_flex = 0.0
        h0 = np.cross(p0, n0)
        p_ref = _transport(n0, u_ref, p0)
        h_ref = np.cross(p_ref, u_ref)
        # Shoulder rotation = transport(u_ref -> n) * swing(h_ref, -alpha) * fix,
        # fix taking the rest arm frame [u0, h0, u0 x h0] to the reference frame.
        g_ref = np.column_stack([u_ref, h_ref, p_ref])
        f0 = np.column_stack([u0, h0, np.cross(u0, h0)])
        shoulder = p[sh] - p[0]
        # the torso capsule's axis (pelvis to between the shoulders), from the shoulder
        torso_a, torso_b = p[rig.index("sacroiliac")] - p[sh], chest - p[sh]
        mid = 0.5 * (torso_a + torso_b)
        end_site = rig.end_sites[wr] or (0.1, 0.0, 0.0)
        row = np.concatenate([
            shoulder + rig.offsets[0], u_ref, [a, b],
            [math.sqrt(a * a + b * b + 2 * a * b * math.cos(hi)),
             math.sqrt(a * a + b * b + 2 * a * b * math.cos(lo))],
            n0, h0, h_ref, Rotation.from_matrix(g_ref @ f0.T).as_quat(),
            [math.cos(rest_flex / 2), math.sin(rest_flex / 2)],
            np.cross(u_ref, h_ref), np.concatenate([h_ref, [0.0]]),
            torso_a, torso_b - torso_a, [float((torso_b - torso_a) @ (torso_b - torso_a))],
            [mid[0], mid[2]], [_OUTWARD[side], 0.0, 0.0], _unit(off_f),
            [max(0.02, float(np.linalg.norm(end_site))), need]])
        rows.append(row)
        joints.append(sh)
    sides = np.array(rows, dtype=float)
    if sides.shape[1] != _WIDTH:
        raise AssertionError(f"arm constants: {sides.shape[1]} columns, the layout says {_WIDTH}")
    sides.setflags(write=False)
    arms = _Arms(sides, np.array(joints + [rig.index("vl5"), rig.index("skullbase")],
                                 dtype=np.intp), float(rig.wrist_bend),
                 ((float(sides[0, D_MIN]), float(sides[0, D_MAX])),
                  (float(sides[1, D_MIN]), float(sides[1, D_MAX]))))
    _CACHE[rig] = arms
    return arms


def reach_limits(rig: Rig, side: str) -> tuple[float, float]:
    """(closest, farthest) shoulder-wrist distance the elbow limits allow."""
    return _constants(rig).reach[0 if side in ("right", "r") else 1]


def reach_radius(rig: Rig, side: str, reach_factor: float = 1.0) -> float:
    """Radius of the planner's reach sphere around the shoulder on ``side``."""
    return reach_limits(rig, side)[1] * reach_factor


def rest_targets(rig: Rig, shape: tuple[int, ...] = ()) -> BodyTargets:
    """Targets that solve to the T-pose: wrists at rest, no torso or head turn."""
    def at(p: np.ndarray) -> np.ndarray:
        return np.broadcast_to(p, shape + (3,)).copy()
    zero = np.zeros(shape + (3,))
    return BodyTargets(at(rig.wrist("right")), at(rig.wrist("left")), zero, zero.copy())


# --- the public solve --------------------------------------------------------

def solve_pose(rig: Rig, targets: BodyTargets, root_position: np.ndarray | None = None) -> Pose:
    """Local joint rotations that put the wrists on their targets, for one
    frame ((3,) targets) or many ((..., 3)). ``root_position`` (..., 3)
    defaults to the rig's rest root position."""
    parts = [np.asarray(v, dtype=float) for v in
             (targets.right_wrist, targets.left_wrist, targets.torso, targets.head)]
    lead = np.broadcast_shapes(*(v.shape[:-1] for v in parts))
    if targets.hands is not None:
        hands = np.asarray(targets.hands, dtype=float)
        lead = np.broadcast_shapes(lead, hands.shape[:-2])
        parts += [hands[..., 0, :], hands[..., 1, :]]
    rows = np.empty(lead + (len(parts), 3))
    for k, v in enumerate(parts):
        rows[..., k, :] = v
    rot = _solved(rig, rows.reshape(-1, len(parts), 3)).reshape(lead + (len(rig), 4))
    root = rig.offsets[0] if root_position is None else np.asarray(root_position, dtype=float)
    return Pose(np.broadcast_to(root, lead + (3,)).copy(), rot)


def solve_pose_rows(rig: Rig, rows: ArrayLike) -> Pose:
    """``solve_pose`` of one frame's targets as one (6, 3) array of rows:
    right and left wrist, torso, head, the right and left hand's leads (the
    rows ``MotionPlan.sample_rows`` gives; the live frame thread)."""
    rows = np.asarray(rows, dtype=float)
    return Pose(rig.offsets[0].copy(), _solved(rig, rows.reshape(1, -1, 3))[0])


def elbow_turns(rig: Rig, targets: BodyTargets) -> np.ndarray:
    """The contact check's swivel (..., 2) in radians, right and left arm, that
    ``solve_pose`` applies for ``targets`` (0: the direction field's elbow is clear)."""
    c = _constants(rig)
    right = np.asarray(targets.right_wrist, dtype=float)
    left = np.asarray(targets.left_wrist, dtype=float)
    lead = np.broadcast_shapes(right.shape[:-1], left.shape[:-1])
    wrists = np.empty(lead + (2, 3))
    wrists[..., 0, :], wrists[..., 1, :] = right, left
    out = np.empty(lead + (2,))
    _turns(c.sides, wrists.reshape(-1, 2, 3), out.reshape(-1, 2))
    return out


def _solved(rig: Rig, rows: np.ndarray) -> np.ndarray:
    """Local rotations (n, joints, 4) for target rows (n, 4 or 6, 3)."""
    c = _constants(rig)
    out = np.zeros((rows.shape[0], len(rig), 4))
    out[..., 3] = 1.0
    _solve(c.sides, c.joints, c.wrist_bend, np.ascontiguousarray(rows), out)
    return out


# --- the kernels -------------------------------------------------------------

@kernel
def _solve(sides: np.ndarray, joints: np.ndarray, wrist_bend: float, rows: np.ndarray,
           out: np.ndarray) -> None:
    """Per frame f: rows[f] is (right, left, torso, head[, right lead, left
    lead]); out[f] (joints, 4), identity where nothing turns, gets the spine's
    rotations, each arm's shoulder and elbow and, with leads, its wrist."""
    for f in range(rows.shape[0]):
        r = rows[f]
        o = out[f]
        o[joints[2], 0], o[joints[2], 1], o[joints[2], 2], o[joints[2], 3] = \
            from_rotvec(r[2, 0], r[2, 1], r[2, 2])
        o[joints[3], 0], o[joints[3], 1], o[joints[3], 2], o[joints[3], 3] = \
            from_rotvec(r[3, 0], r[3, 1], r[3, 2])
        for i in range(2):
            c = sides[i]
            shoulder, elbow = _arm(c, r[i, 0] - c[BASE], r[i, 1] - c[BASE + 1],
                                   r[i, 2] - c[BASE + 2])
            j = joints[i]
            o[j, 0], o[j, 1], o[j, 2], o[j, 3] = shoulder
            o[j + 1, 0], o[j + 1, 1], o[j + 1, 2], o[j + 1, 3] = elbow
            if rows.shape[1] > 4:
                o[j + 2, 0], o[j + 2, 1], o[j + 2, 2], o[j + 2, 3] = \
                    _wrist(c, wrist_bend, shoulder, elbow, r[4 + i])


@kernel
def _turns(sides: np.ndarray, wrists: np.ndarray, out: np.ndarray) -> None:
    """The swivel angle of each arm (n, 2) for wrist targets (n, 2, 3)."""
    for f in range(wrists.shape[0]):
        for i in range(2):
            c = sides[i]
            n, w, axis, degenerate, cos_alpha, _ = _directions(
                c, wrists[f, i, 0] - c[BASE], wrists[f, i, 1] - c[BASE + 1],
                wrists[f, i, 2] - c[BASE + 2])
            out[f, i] = _swivel(c, n, w, axis, degenerate, cos_alpha)


@kernel
def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _smooth(x: float) -> float:
    """Smoothstep of x clipped to [0, 1]: 0 and 1 with zero slope at the ends."""
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    return x * x * (3.0 - 2.0 * x)


@kernel
def _vec(c: np.ndarray, k: int) -> Vec:
    """Three of an arm's constants from column k, as a vector."""
    return (c[k], c[k + 1], c[k + 2])


@kernel
def _directions(c: np.ndarray, rx: float, ry: float, rz: float
                ) -> tuple[Vec, float, Vec, bool, float, float]:
    """For shoulder -> wrist (rx, ry, rz): the unit direction n to the target,
    1 + n . ray (w), the transport's axis, whether it is degenerate, the
    cosine of the shoulder's opening angle and the reachable distance."""
    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
    # A target on the shoulder itself has no direction: reach along the rest arm.
    n = (rx / dist, ry / dist, rz / dist) if dist > _TINY else _vec(c, REST_DIR)
    d = min(max(dist, c[D_MIN]), c[D_MAX])
    a, b = c[UPPER], c[FORE]
    cos_alpha = min(max((a * a + d * d - b * b) / (2 * a * d), -1.0), 1.0)
    ray = _vec(c, RAY)
    w = 1.0 + _dot(n, ray)
    return n, w, _cross(ray, n), w < _TINY, cos_alpha, d


@kernel
def _arm(c: np.ndarray, rx: float, ry: float, rz: float) -> tuple[Quat, Quat]:
    """One arm: shoulder -> wrist (rx, ry, rz) -> the shoulder's and the elbow's rotations."""
    n, w, axis, degenerate, cos_alpha, d = _directions(c, rx, ry, rz)
    a, b = c[UPPER], c[FORE]
    cos_flex = min(max((d * d - a * a - b * b) / (2 * a * b), -1.0), 1.0)
    # Half-angle cosines and sines straight from the full-angle cosines: no trig calls.
    cf, sf = math.sqrt(0.5 * (1 + cos_flex)), math.sqrt(0.5 * (1 - cos_flex))
    ca, sa = math.sqrt(0.5 * (1 + cos_alpha)), math.sqrt(0.5 * (1 - cos_alpha))
    # Elbow: a hinge about its rest axis by (flexion - rest flexion).
    cr, sr = c[REST_COS], c[REST_SIN]
    s_el = sf * cr - cf * sr
    elbow = (c[HINGE] * s_el, c[HINGE + 1] * s_el, c[HINGE + 2] * s_el, cf * cr + sf * sr)
    # Shoulder: minimal rotation from the reference ray to n (singular only at
    # _SINGULAR, kept finite there), then the swing that opens the elbow angle.
    if degenerate:
        tq = (c[HINGE_REF_Q], c[HINGE_REF_Q + 1], c[HINGE_REF_Q + 2], c[HINGE_REF_Q + 3])
    else:
        tq = (axis[0], axis[1], axis[2], w)
    norm = math.sqrt(tq[0] ** 2 + tq[1] ** 2 + tq[2] ** 2 + tq[3] ** 2)
    transport = (tq[0] / norm, tq[1] / norm, tq[2] / norm, tq[3] / norm)
    swing = (c[HINGE_REF] * -sa, c[HINGE_REF + 1] * -sa, c[HINGE_REF + 2] * -sa, ca)
    half = 0.5 * _swivel(c, n, w, axis, degenerate, cos_alpha)
    sh = math.sin(half)
    turn = (n[0] * sh, n[1] * sh, n[2] * sh, math.cos(half))
    shoulder = mul(mul(turn, transport), swing)
    return mul(shoulder, (c[FIX], c[FIX + 1], c[FIX + 2], c[FIX + 3])), elbow


@kernel
def _clearance(c: np.ndarray, ex: float, ey: float, ez: float) -> float:
    """The least distance of the elbow and the upper arm's middle (the arm
    crossing at shoulder height) from the torso axis (shoulder-relative)."""
    ax, ay, az = c[TORSO_A], c[TORSO_A + 1], c[TORSO_A + 2]
    bx, by, bz = c[TORSO_AB], c[TORSO_AB + 1], c[TORSO_AB + 2]
    span = c[SPAN]
    best = math.inf
    for k in (1.0, 0.5):
        px, py, pz = ex * k - ax, ey * k - ay, ez * k - az
        t = min(max((px * bx + py * by + pz * bz) / span, 0.0), 1.0)
        best = min(best, math.sqrt((px - bx * t) ** 2 + (py - by * t) ** 2 + (pz - bz * t) ** 2))
    return best


@kernel
def _swivel(c: np.ndarray, n: Vec, w: float, axis: Vec, degenerate: bool,
            cos_alpha: float) -> float:
    """The contact check of the elbow: the turn about the shoulder-wrist line
    that swings an elbow the direction field would put into the torso out
    and away from it (0 for elbows already clear).

    The turn is about the *least* one that brings the elbow (and the upper
    arm's middle) to ``need + CLEAR_BAND`` from the torso axis: the share of
    the way out (SWIVEL_STEPS samples) along which it would be short. Turning
    all the way out in proportion to a shortfall over a 4 cm band made the
    slope the whole turn over the band (~20 deg/cm: 20 deg per 60 fps frame
    on a lead-in toward the chest); the least turn's slope is set by the
    elbow circle's geometry, a few deg/cm, and it turns only as far as needed."""
    # The field's elbow direction: the reference one (perpendicular to the
    # reference ray) carried by the minimal rotation from the ray to n.
    p_ref = _vec(c, P_REF)
    if degenerate:
        p = (-p_ref[0], -p_ref[1], -p_ref[2])
    else:
        cv = _cross(axis, p_ref)
        ccv = _cross(axis, cv)
        p = (p_ref[0] + cv[0] + ccv[0] / w, p_ref[1] + cv[1] + ccv[1] / w,
             p_ref[2] + cv[2] + ccv[2] / w)
    pn = _dot(p, n)
    p = (p[0] - pn * n[0], p[1] - pn * n[1], p[2] - pn * n[2])
    size = max(math.sqrt(_dot(p, p)), _TINY)
    ref = (p[0] / size, p[1] / size, p[2] / size)
    a = c[UPPER]
    s_along = a * cos_alpha
    along = (s_along * n[0], s_along * n[1], s_along * n[2])
    rho = a * math.sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha))
    goal = c[NEED] + CLEAR_BAND
    natural = _clearance(c, along[0] + rho * ref[0], along[1] + rho * ref[1],
                         along[2] + rho * ref[2])
    # An elbow the field keeps clear by more than goal + 2 SOFT_M does not
    # turn (eased in over the last SOFT_M), so whether one arm turns never
    # depends on the other arm or on other frames solved with it.
    if natural >= goal + 2.0 * SOFT_M:
        return 0.0
    # Continuity: no turn where the way out is ambiguous (away opposite the
    # field's elbow, where the turn's sign flips) or for targets not in front
    # of the shoulder (no hanging elbow meets the chest there); eased fades,
    # so the angle's slope has no step either.
    fade_front = _smooth((n[2] - FRONT_RAMP[0]) / (FRONT_RAMP[1] - FRONT_RAMP[0]))
    q = _cross(n, ref)
    # Away from the torso: from the axis through the elbow circle's centre,
    # horizontal, biased to the side (an elbow that clears the chest goes
    # out, not up in front), then into the circle's plane.
    ax, az = along[0] - c[MID_X], along[2] - c[MID_Z]
    size = max(math.sqrt(ax * ax + az * az), _TINY)
    away = (0.3 * ax / size + c[OUT], c[OUT + 1], 0.3 * az / size + c[OUT + 2])
    an = _dot(away, n)
    away = (away[0] - an * n[0], away[1] - an * n[1], away[2] - an * n[2])
    turn = math.atan2(_dot(away, q), _dot(away, ref))
    fade = (_smooth((WRAP_END - abs(turn)) / (WRAP_END - WRAP_START)) * fade_front
            * _smooth((goal + 2.0 * SOFT_M - natural) / SOFT_M))
    if fade == 0.0:
        return 0.0
    return turn * _least(c, along, rho, ref, q, turn, goal) * fade


@kernel
def _least(c: np.ndarray, along: Vec, rho: float, ref: Vec, q: Vec, turn: float,
           goal: float) -> float:
    """The share of the way out along which the elbow is short of the goal,
    each sample counted by a smoothstep over +-SOFT_M of clearance: a smooth
    function of the target (C1) that rises from 0 before the elbow reaches
    the goal and, where turning gains little, moves no faster than the
    clearance does over 2 SOFT_M. The samples' elbows are
    along + rho (cos ang ref + sin ang q), ref and q unit and perpendicular
    to each other and to along, so |elbow|^2 = |along|^2 + rho^2 for all of
    them, and their projections on the torso axis and its end are sums of a
    few scalars projected once here (the elbow, k = 1, and the upper arm's
    middle, k = 1/2)."""
    a, ab, span = _vec(c, TORSO_A), _vec(c, TORSO_AB), c[SPAN]
    al_ab, ref_ab, q_ab, a_ab = _dot(along, ab), _dot(ref, ab), _dot(q, ab), _dot(a, ab)
    al_a, ref_a, q_a = _dot(along, a), _dot(ref, a), _dot(q, a)
    e_e = _dot(along, along) + rho * rho
    aa = _dot(a, a)
    full = e_e + aa                      # |k e - a|^2 = k^2 e.e - 2 k e.a + a.a
    half = 0.25 * e_e + aa
    inv_soft2 = 1.0 / (2.0 * SOFT_M)
    top = goal + SOFT_M
    total = 0.0
    for k in range(SWIVEL_STEPS):
        ang = turn * ((k + 0.5) / SWIVEL_STEPS)
        cs, sn = rho * math.cos(ang), rho * math.sin(ang)
        e_ab = al_ab + cs * ref_ab + sn * q_ab         # elbow . ab
        e_a = al_a + cs * ref_a + sn * q_a             # elbow . a
        along_k = e_ab - a_ab                          # the elbow (k = 1)
        t = min(max(along_k / span, 0.0), 1.0)
        d2 = full - 2.0 * e_a - t * (2.0 * along_k - t * span)
        best = math.sqrt(d2) if d2 > 0.0 else 0.0
        along_k = 0.5 * e_ab - a_ab                    # the upper arm's middle (k = 1/2)
        t = min(max(along_k / span, 0.0), 1.0)
        d2 = half - e_a - t * (2.0 * along_k - t * span)
        gap = math.sqrt(d2) if d2 > 0.0 else 0.0
        total += _smooth((top - min(best, gap)) * inv_soft2)
    return total / SWIVEL_STEPS


@kernel
def _wrist(c: np.ndarray, wrist_bend: float, shoulder: Quat, elbow: Quat,
           lead: np.ndarray) -> Quat:
    """The local wrist rotation: the hand turned from the forearm's line
    toward ``lead`` (its part across the forearm), by atan(|lead| / hand
    length), at most the rig's wrist_bend."""
    fore = mul(shoulder, elbow)                       # forearm frame, in vl5's
    u = rotate(fore, _vec(c, FORE_DIR))               # forearm direction
    lx, ly, lz = lead[0], lead[1], lead[2]
    lu = lx * u[0] + ly * u[1] + lz * u[2]
    across = (lx - lu * u[0], ly - lu * u[1], lz - lu * u[2])
    size = math.sqrt(_dot(across, across))
    angle = min(math.atan(size / c[HAND]), wrist_bend)
    scale = max(size, _TINY)
    ax = _cross(u, across)
    # the turn in vl5's frame, carried into the forearm's: conj(F) * R * F
    local = rotate((-fore[0], -fore[1], -fore[2], fore[3]),
                   (ax[0] / scale, ax[1] / scale, ax[2] / scale))
    half = 0.5 * angle
    sh = math.sin(half)
    return (local[0] * sh, local[1] * sh, local[2] * sh, math.cos(half))
