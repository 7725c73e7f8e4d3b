"""Inverse kinematics (docs/DESIGN.md §5.2): body targets -> a Pose, vectorised over frames.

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
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, Rig
from live.body.rotations import cross, quat_from_rotvec, quat_multiply

_SIDES = ("right", "left")   # the stacking order of the two arms below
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
WRAP_START, WRAP_END = 2.0, 2.8   # radians of turn over which it fades out (see _swivel)
FRONT_RAMP = (0.1, 0.4)           # forward share of the target direction: no turn .. full turn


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


@dataclass(frozen=True, eq=False)
class _ArmConstants:
    """Per-rig values for both arms, stacked (right, left) on the first axis."""

    shoulder: np.ndarray   # (2, 3) rest shoulder, relative to the rest root
    ray: np.ndarray        # (2, 3) reference ray of the elbow field (minus the singular one)
    upper: np.ndarray      # (2,) upper-arm lengths a
    fore: np.ndarray       # (2,) forearm lengths b
    d_min: np.ndarray      # (2,) closest reachable shoulder-wrist distance (max flexion)
    d_max: np.ndarray      # (2,) farthest (min flexion; a + b when it is 0)
    rest_dir: np.ndarray   # (2, 3) rest shoulder -> wrist direction
    hinge_ref: np.ndarray  # (2, 3) elbow hinge of the reference frame
    hinge: np.ndarray      # (2, 3) elbow hinge axis in the shoulder's (rest) frame
    frame_fix: np.ndarray  # (2, 4) rest-frame correction, see _constants
    rest_half: np.ndarray  # (2, 2) cos, sin of half the rest flexion
    joints: np.ndarray     # (2,) shoulder indices; elbows follow at +1, as in LOA1
    spine: tuple[int, int]  # vl5, skullbase
    torso: np.ndarray      # (2, 2, 3) the torso capsule's axis ends, relative to each shoulder
    need: float            # elbow to torso axis distance that clears (radii + margin)
    outward: np.ndarray    # (2, 3) unit x away from the midline, per side
    fore_dir: np.ndarray   # (2, 3) rest forearm direction (elbow -> wrist)
    hand: np.ndarray       # (2,) hand lengths (wrist -> end site)
    p_ref: np.ndarray      # (2, 3) the field's elbow direction at the reference ray
    hinge_ref_q: np.ndarray  # (2, 4) a half turn about hinge_ref (the transport where degenerate)


_CACHE: weakref.WeakKeyDictionary[Rig, _ArmConstants] = weakref.WeakKeyDictionary()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# Small-array helpers for the per-frame path. One frame is a few (2, 3)
# arrays, where numpy's per-call bookkeeping, not the arithmetic, is the
# cost: np.sum / np.linalg.norm / np.clip take 5-7 us each there, a matrix
# product with ones or a bare ufunc 1-4 us (measured on this machine).
_ONES3 = np.ones(3)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products (...) of (..., 3) vectors (a product with ones
    for a few rows; component sums for many, where that product is slow)."""
    p = a * b
    if p.size < _FEW:
        return p @ _ONES3
    return p[..., 0] + p[..., 1] + p[..., 2]


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(v, v))


_FEW = 2048


def _clip(x: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(x, lo), hi)


def _transport(a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by the minimal rotation taking unit a to unit b."""
    c = cross(a, b)
    cv = cross(c, v)
    return v + cv + cross(c, cv) / (1.0 + a @ b)


def _constants(rig: Rig) -> _ArmConstants:
    cached = _CACHE.get(rig)
    if cached is not None:
        return cached
    lo, hi = rig.elbow_flexion
    rows: list[dict[str, np.ndarray | float]] = []
    for side in _SIDES:
        inward, up, back = _SINGULAR
        u_ref = -_unit(np.array([-inward * _OUTWARD[side], up, -back]))
        sh, el, wr = rig.joint(side, "shoulder"), rig.joint(side, "elbow"), rig.joint(side, "wrist")
        off_u, off_f = rig.offsets[el], rig.offsets[wr]
        a, b = float(np.linalg.norm(off_u)), float(np.linalg.norm(off_f))
        u0, v0 = off_u / a, off_f / b
        n0 = _unit(off_u + off_f)
        bend = cross(u0, v0)
        if np.linalg.norm(bend) > 1e-6:
            # A bent rest arm: the elbow leans off the shoulder-wrist line toward u0.
            p0 = _unit(u0 - (u0 @ n0) * n0)
            rest_flex = math.atan2(float(np.linalg.norm(bend)), float(u0 @ v0))
        else:
            # A straight (T-pose) arm: elbow back, so the forearm hinges to the front.
            behind = np.array([0.0, 0.0, -1.0])
            p0 = _unit(behind - (behind @ n0) * n0)
            rest_flex = 0.0
        h0 = cross(p0, n0)
        p_ref = _transport(n0, u_ref, p0)
        h_ref = cross(p_ref, u_ref)
        # Shoulder rotation = transport(u_ref -> n) * swing(h_ref, -alpha) * fix,
        # fix taking the rest arm frame [u0, h0, u0 x h0] to the reference frame.
        g_ref = np.column_stack([u_ref, h_ref, p_ref])
        f0 = np.column_stack([u0, h0, cross(u0, h0)])
        rows.append(dict(
            shoulder=rig.rest_positions[sh] - rig.rest_positions[0], ray=u_ref, upper=a, fore=b,
            d_min=math.sqrt(a * a + b * b + 2 * a * b * math.cos(hi)),
            d_max=math.sqrt(a * a + b * b + 2 * a * b * math.cos(lo)),
            rest_dir=n0, hinge_ref=h_ref, hinge=h0,
            frame_fix=Rotation.from_matrix(g_ref @ f0.T).as_quat(),
            rest_half=np.array([math.cos(rest_flex / 2), math.sin(rest_flex / 2)]),
            joint=sh))
    consts = _ArmConstants(
        **{k: np.array([r[k] for r in rows], dtype=float)
           for k in ("shoulder", "ray", "upper", "fore", "d_min", "d_max", "rest_dir",
                     "hinge_ref", "hinge", "frame_fix", "rest_half")},
        joints=np.array([r["joint"] for r in rows], dtype=int),
        spine=(rig.index("vl5"), rig.index("skullbase")),
        torso=_torso_axis(rig), need=rig.volume.torso_radius + rig.volume.upper_arm_radius
        + ELBOW_MARGIN, outward=np.array([[_OUTWARD[s], 0.0, 0.0] for s in _SIDES]),
        fore_dir=np.array([_unit(rig.offsets[rig.joint(s, "wrist")]) for s in _SIDES]),
        hand=np.array([max(0.02, float(np.linalg.norm(rig.end_sites[rig.joint(s, "wrist")]
                                                          or (0.1, 0.0, 0.0)))) for s in _SIDES]),
        p_ref=cross(np.array([r["ray"] for r in rows]), np.array([r["hinge_ref"] for r in rows])),
        hinge_ref_q=np.concatenate([np.array([r["hinge_ref"] for r in rows]), np.zeros((2, 1))],
                                   axis=-1))
    if any(rig.index(f"{s[0]}_elbow") != j + 1 for s, j in zip(_SIDES, consts.joints, strict=True)):
        raise AssertionError("LOA1 order puts each elbow right after its shoulder")
    _CACHE[rig] = consts
    return consts


def _torso_axis(rig: Rig) -> np.ndarray:
    """The torso capsule's axis (pelvis to between the shoulders), from each shoulder."""
    p = rig.rest_positions
    chest = 0.5 * (p[rig.index("r_shoulder")] + p[rig.index("l_shoulder")])
    axis = np.stack([p[rig.index("sacroiliac")], chest])
    return np.stack([axis - p[rig.joint(side, "shoulder")] for side in _SIDES])


def reach_limits(rig: Rig, side: str) -> tuple[float, float]:
    """(closest, farthest) shoulder-wrist distance the elbow limits allow."""
    c = _constants(rig)
    i = _SIDES.index(rig.joints[rig.joint(side, "wrist")][0] == "l" and "left" or "right")
    return float(c.d_min[i]), float(c.d_max[i])


def reach_radius(rig: Rig, side: str, reach_factor: float = 1.0) -> float:
    """Radius of the planner's reach sphere around the shoulder on ``side``."""
    return reach_limits(rig, side)[1] * reach_factor


def rest_targets(rig: Rig, shape: tuple[int, ...] = ()) -> BodyTargets:
    """Targets that solve to the T-pose: wrists at rest, no torso or head turn."""
    def at(p: np.ndarray) -> np.ndarray:
        return np.broadcast_to(p, shape + (3,)).copy()
    zero = np.zeros(shape + (3,))
    return BodyTargets(at(rig.wrist("right")), at(rig.wrist("left")), zero, zero.copy())


def _pair(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 2, 3) from two (..., 3): one frame's pair as one small array call."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim == 1 and b.ndim == 1:
        return np.array([a, b])
    return np.stack([a, b], axis=-2)


def solve_pose(rig: Rig, targets: BodyTargets, root_position: np.ndarray | None = None) -> Pose:
    """Local joint rotations that put the wrists on their targets (vectorised).

    ``root_position`` (..., 3) defaults to the rig's rest root position."""
    c = _constants(rig)
    one = _one_frame(targets, root_position)
    if one is not None:
        # one frame (the live path): plain floats throughout, live/body/ik_frame.py
        from live.body.ik_frame import solve_pose_one
        rot, rest_root = solve_pose_one(rig, c, *one)
        return Pose(np.array(rest_root if root_position is None else root_position, dtype=float),
                    rot)
    wrists = _pair(targets.right_wrist, targets.left_wrist)
    spin = _pair(targets.torso, targets.head)
    lead = np.broadcast_shapes(wrists.shape[:-2], spin.shape[:-2])
    shoulder_q, elbow_q = _solve_arms(c, wrists - (c.shoulder + rig.offsets[0]))
    rot = np.zeros(lead + (len(rig), 4))
    rot[..., 3] = 1.0
    rot[..., c.spine, :] = quat_from_rotvec(spin)
    rot[..., c.joints, :] = shoulder_q
    rot[..., c.joints + 1, :] = elbow_q
    if targets.hands is not None:
        rot[..., c.joints + 2, :] = _wrists(c, rig, shoulder_q, elbow_q, targets.hands)
    if root_position is None:
        root = np.broadcast_to(rig.offsets[0], lead + (3,)).copy()
    else:
        root = np.broadcast_to(np.asarray(root_position, dtype=float), lead + (3,)).copy()
    return Pose(root, rot)


def solve_pose_rows(rig: Rig, rows: tuple[tuple[float, float, float], ...]) -> Pose:
    """``solve_pose`` of one frame's targets as plain floats, the rows of
    ``MotionPlan.sample_rows`` (the live frame thread): the same pose."""
    from live.body.ik_frame import solve_pose_floats
    rot, rest_root = solve_pose_floats(rig, _constants(rig), rows[0], rows[1], rows[2], rows[3],
                                       rows[4:6])
    return Pose(np.array(rest_root, dtype=float), rot)


def _one_frame(targets: BodyTargets, root_position: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None] | None:
    """The targets as float arrays if they are one frame's ((3,) each, hands
    (2, 3) or None, a (3,) root or None); None otherwise."""
    parts = tuple(np.asarray(v, dtype=float) for v in
                  (targets.right_wrist, targets.left_wrist, targets.torso, targets.head))
    if any(p.shape != (3,) for p in parts):
        return None
    if root_position is not None and np.shape(root_position) != (3,):
        return None
    hands = None if targets.hands is None else np.asarray(targets.hands, dtype=float)
    if hands is not None and hands.shape != (2, 3):
        return None
    return parts[0], parts[1], parts[2], parts[3], hands


def _wrists(c: _ArmConstants, rig: Rig, shoulder_q: np.ndarray, elbow_q: np.ndarray,
            lead: np.ndarray) -> np.ndarray:
    """Local wrist rotations (..., 2, 4): each hand turned from the forearm's
    line toward ``lead`` (its part across the forearm), by atan(|lead| / hand
    length), at most the rig's wrist_bend."""
    if shoulder_q.ndim == 2 and np.ndim(lead) == 2:
        # one frame (the live path): plain floats, as in _solve_arms
        from live.body.ik_frame import wrists_one
        return wrists_one(c, rig.wrist_bend, shoulder_q, elbow_q, lead)
    fore = quat_multiply(shoulder_q, elbow_q)            # forearm frame, in vl5's
    u = _rotate(fore, c.fore_dir)                        # forearm direction
    lead = np.asarray(lead, dtype=float)
    across = lead - _dot(lead, u)[..., None] * u
    size = _norm(across)
    angle = np.minimum(np.arctan(size / c.hand), rig.wrist_bend)
    axis = cross(u, across) / np.maximum(size, _TINY)[..., None]
    # the turn in vl5's frame, carried into the forearm's: conj(F) * R * F
    local_axis = _rotate(fore * np.array([-1.0, -1.0, -1.0, 1.0]), axis)
    half = 0.5 * angle
    return np.concatenate([local_axis * np.sin(half)[..., None], np.cos(half)[..., None]], axis=-1)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) turned by unit quaternions q (..., 4), (x, y, z, w)."""
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def _solve_arms(c: _ArmConstants, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shoulder and elbow quaternions (..., 2, 4) for shoulder -> wrist vectors (..., 2, 3)."""
    if reach.ndim == 2:
        # one frame (the live path): the same maths in plain floats, ~4x faster there
        from live.body.ik_frame import solve_arms_one
        return solve_arms_one(c, reach)
    n, w, axis, degenerate, cos_alpha, d = _arm_directions(c, reach)
    a, b = c.upper, c.fore
    cos_flex = _clip((d * d - a * a - b * b) / (2 * a * b), -1.0, 1.0)
    # Half-angle cosines and sines straight from the full-angle cosines: no trig calls.
    cf, sf = np.sqrt(0.5 * (1 + cos_flex)), np.sqrt(0.5 * (1 - cos_flex))
    ca, sa = np.sqrt(0.5 * (1 + cos_alpha)), np.sqrt(0.5 * (1 - cos_alpha))
    # Elbow: a hinge about its rest axis by (flexion - rest flexion).
    cr, sr = c.rest_half[:, 0], c.rest_half[:, 1]
    elbow = np.concatenate([c.hinge * (sf * cr - cf * sr)[..., None],
                            (cf * cr + sf * sr)[..., None]], axis=-1)
    # Shoulder: minimal rotation from the reference ray to n (singular only at
    # _SINGULAR, kept finite there), then the swing that opens the elbow angle.
    transport = np.concatenate([axis, w[..., None]], axis=-1)
    if degenerate.any():
        transport = np.where(degenerate, c.hinge_ref_q, transport)
    transport = transport / np.sqrt((transport * transport).sum(axis=-1, keepdims=True))
    swing = np.concatenate([c.hinge_ref * -sa[..., None], ca[..., None]], axis=-1)
    phi = _swivel_angle(c, n, w, axis, degenerate, cos_alpha)
    half = 0.5 * phi
    turn = np.concatenate([n * np.sin(half)[..., None], np.cos(half)[..., None]], axis=-1)
    shoulder = quat_multiply(quat_multiply(turn, transport), swing)
    return quat_multiply(shoulder, c.frame_fix), elbow


def _arm_directions(c: _ArmConstants, reach: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                               np.ndarray]:
    """Unit direction n to each target, 1 + n . ray (w), the transport's axis,
    where it is degenerate, the cosine of the shoulder's opening angle and the
    reachable shoulder-wrist distance."""
    dist = _norm(reach)
    # A target on the shoulder itself has no direction: reach along the rest arm.
    n = reach / np.maximum(dist, _TINY)[..., None]
    if (dist <= _TINY).any():
        n = np.where((dist > _TINY)[..., None], n, c.rest_dir)
    d = _clip(dist, c.d_min, c.d_max)
    a, b = c.upper, c.fore
    cos_alpha = _clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
    w = 1.0 + _dot(n, c.ray)
    return n, w, cross(c.ray, n), (w < _TINY)[..., None], cos_alpha, d


def elbow_turns(rig: Rig, targets: BodyTargets) -> np.ndarray:
    """The contact check's swivel (..., 2) in radians, right and left arm, that
    ``solve_pose`` applies for ``targets`` (0: the direction field's elbow is clear)."""
    c = _constants(rig)
    wrists = _pair(targets.right_wrist, targets.left_wrist)
    return _swivel_angle(c, *_arm_directions(c, wrists - (c.shoulder + rig.offsets[0]))[:5])


def _swivel_angle(c: _ArmConstants, n: np.ndarray, w: np.ndarray, axis: np.ndarray,
                  degenerate: np.ndarray, cos_alpha: np.ndarray) -> np.ndarray:
    """The contact check of the elbow: the turn (..., 2) about the shoulder-wrist
    line that swings an elbow the direction field would put into the torso out
    and away from it (0 for elbows already clear).

    The turn is about the *least* one that brings the elbow (and the upper
    arm's middle) to ``need + CLEAR_BAND`` from the torso axis: the share of
    the way out (``_SWIVEL_STEPS``) along which it would be short. Turning all
    the way out in proportion to a shortfall over a 4 cm band made the slope
    the whole turn over the band (~20 deg/cm: 20 deg per 60 fps frame on a
    lead-in toward the chest); the least turn's slope is set by the elbow
    circle's geometry, a few deg/cm, and it turns only as far as needed."""
    # The field's elbow direction p: the reference one transported to n.
    ref = _transport_ref(c, n, w, axis, degenerate)
    a = c.upper
    along = (a * cos_alpha)[..., None] * n
    rho = (a * np.sqrt(np.maximum(0.0, 1.0 - cos_alpha * cos_alpha)))[..., None]
    goal = c.need + CLEAR_BAND
    natural = _clearance(c.torso[:, 0], c.torso[:, 1], along + rho * ref)
    near = natural < goal + 2.0 * SOFT_M
    if not np.any(near):
        return np.zeros(n.shape[:-1])
    # Only the arms near the chest go on, as rows (k, ...) with their side's
    # constants: offline most frames of an arm are clear, and the way out's
    # samples are 24 points a row.
    rows = np.nonzero(near)
    side = rows[-1]
    n, ref, along, rho, natural = n[rows], ref[rows], along[rows], rho[rows], natural[rows]
    q = cross(n, ref)
    # Away from the torso: from the axis through the elbow circle's centre,
    # horizontal, then into the circle's plane.
    mid = 0.5 * (c.torso[:, 0] + c.torso[:, 1])
    away = along - mid[side]
    away[..., 1] = 0.0
    # biased to the side: an elbow that clears the chest goes out, not up in front
    away = 0.3 * away / np.maximum(_norm(away), _TINY)[..., None] + c.outward[side]
    away -= _dot(away, n)[..., None] * n
    turn = np.arctan2(_dot(away, q), _dot(away, ref))
    # The share of the way out along which the elbow is short of the goal,
    # each sample counted by a smoothstep over +-SOFT_M of clearance: a smooth
    # function of the target (C1), that rises from 0 before the elbow reaches
    # the goal and, where turning gains little (near the way out's end), moves
    # no faster than the clearance does over 2 SOFT_M.
    ang = turn[..., None] * _SWIVEL_STEPS
    elbows = along[..., None, :] + rho[..., None, :] * (np.cos(ang)[..., None] * ref[..., None, :]
                                                      + np.sin(ang)[..., None] * q[..., None, :])
    gap = _clearance(c.torso[side, None, 0], c.torso[side, None, 1], elbows)
    least = np.mean(_smooth((goal + SOFT_M - gap) / (2.0 * SOFT_M)), axis=-1)
    # Continuity: no turn where the way out is ambiguous (away opposite the
    # field's elbow, where the turn's sign flips) or for targets not in front
    # of the shoulder (no hanging elbow meets the chest there); eased fades,
    # so the angle's slope has no step either.
    # An elbow the field keeps clear by more than goal + 2 SOFT_M does not turn
    # (eased in over the last SOFT_M), so whether one arm turns never depends
    # on the other arm or on other frames solved with it.
    fade = (_smooth((WRAP_END - np.abs(turn)) / (WRAP_END - WRAP_START))
            * _smooth((n[..., 2] - FRONT_RAMP[0]) / (FRONT_RAMP[1] - FRONT_RAMP[0]))
            * _smooth((goal + 2.0 * SOFT_M - natural) / SOFT_M))
    out = np.zeros(near.shape)
    out[rows] = turn * least * fade
    return out


# Samples of the swivel's way out (mid-points), as shares of the turn toward ``away``.
_SWIVEL_STEPS = (np.arange(12) + 0.5) / 12
SOFT_M = 0.01   # metres of clearance each sample of the way out is eased over


def _smooth(x: np.ndarray) -> np.ndarray:
    """Smoothstep of x clipped to [0, 1]: 0 and 1 with zero slope at the ends."""
    x = _clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _clearance(a: np.ndarray, b: np.ndarray, elbow: np.ndarray) -> np.ndarray:
    """The least distance of the elbow and the upper arm's middle (the arm
    crossing at shoulder height) from the torso axis a-b (shoulder-relative).
    Both points go through one distance (a new axis): per-call cost, not
    arithmetic, is what a frame pays."""
    ab = b - a
    e = elbow[..., None, :] * _ELBOW_AND_MIDDLE - a[..., None, :]
    ab = ab[..., None, :]
    span = _dot(ab, ab)
    along = _dot(e, ab)
    t = _clip(along / span, 0.0, 1.0)
    # |e - t ab|^2 expanded: scalars, not another array of vectors
    return np.sqrt(np.maximum(_dot(e, e) - t * (2.0 * along - t * span), 0.0)).min(axis=-1)


_ELBOW_AND_MIDDLE = np.array([[1.0], [0.5]])   # the points of the upper arm checked, (2, 1)


def _transport_ref(c: _ArmConstants, n: np.ndarray, w: np.ndarray, axis: np.ndarray,
                   degenerate: np.ndarray) -> np.ndarray:
    """The field's elbow direction at n: the reference one (p_ref, perpendicular
    to the reference ray) carried by the minimal rotation from the ray to n."""
    p_ref = c.p_ref
    cv = cross(axis, p_ref)
    # (a where only where needed: on one frame each call is most of the cost)
    if degenerate.any():
        p = p_ref + cv + cross(axis, cv) / np.where(degenerate, 1.0, w[..., None])
        p = np.where(degenerate, -p_ref, p)
    else:
        p = p_ref + cv + cross(axis, cv) / w[..., None]
    p -= _dot(p, n)[..., None] * n
    return p / np.maximum(_norm(p), _TINY)[..., None]
