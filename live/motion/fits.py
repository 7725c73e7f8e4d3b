"""The planner's fits as kernels (docs/DESIGN.md §4.3, §4.4): a chain's
Bezier controls, whether a chain stays in reach, the reach fit's bisection
of a segment's heights, and the speed check of a right-hand part.

Each is written once over plain arrays and scalars; ``planner.plan_segment``
shapes the records around them. The arithmetic is elementwise IEEE (no
fastmath), term for term as the vectorised numpy it replaced, so a fit's
decisions (a bisection step, a try accepted) are those of that numpy.
"""
from __future__ import annotations

import math

import numpy as np

from live.jit import kernel
from live.motion.bezier import ARC_SAMPLES
from live.motion.sampling import arc_row, pieces_point

MIN_DUR = 1e-6       # a piece shorter than this is dropped (timeline.make_pieces)
TINY = 1e-12         # a vector shorter than this has no direction (bezier.unit)


@kernel
def chain_into(q: np.ndarray, times: np.ndarray, shapes: np.ndarray, intensity: np.ndarray,
               out_dir: np.ndarray, tan0: np.ndarray, off0: np.ndarray, l1: float, l2: float,
               bounce: float, v_max: float, ctrl: np.ndarray, tan: np.ndarray,
               rebound: np.ndarray, is_break: np.ndarray) -> None:
    """Controls (n, 4, 3) into ``ctrl`` of the chain ``q`` (n + 1, 3) at
    ``times`` (live/motion/trajectory.py says how); the inner points' tangents,
    rebounds (n - 1, 3) and breaks (n - 1,) into ``tan``, ``rebound``,
    ``is_break``. ``tan0``, ``off0``: how the chain leaves ``q[0]`` (both
    zero: straight along the chord)."""
    n = q.shape[0] - 1
    for k in range(n):
        for d in range(3):
            c = q[k + 1, d] - q[k, d]
            ctrl[k, 0, d] = q[k, d]
            ctrl[k, 1, d] = q[k, d] + c / 3.0
            ctrl[k, 2, d] = q[k + 1, d] - c / 3.0
            ctrl[k, 3, d] = q[k + 1, d]
    if n < 1:
        return
    straight = True
    for d in range(3):
        if tan0[d] != 0.0 or off0[d] != 0.0:
            straight = False
    if not straight:
        length = _chord_length(q, 0)
        for d in range(3):
            ctrl[0, 1, d] = q[0, d] + tan0[d] * length / 3.0 + off0[d]
    for j in range(n - 1):
        len_in, len_out = _chord_length(q, j), _chord_length(q, j + 1)
        # SMOOTH: collinear controls along the neighbours' tangent
        tx, ty, tz = q[j + 2, 0] - q[j, 0], q[j + 2, 1] - q[j, 1], q[j + 2, 2] - q[j, 2]
        norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        if norm > TINY:
            tx, ty, tz = tx / norm, ty / norm, tz / norm
        elif len_out > TINY:        # the leaving chord's direction
            tx = (q[j + 2, 0] - q[j + 1, 0]) / len_out
            ty = (q[j + 2, 1] - q[j + 1, 1]) / len_out
            tz = (q[j + 2, 2] - q[j + 1, 2]) / len_out
        else:
            tx, ty, tz = 0.0, 0.0, 0.0
        tan[j, 0], tan[j, 1], tan[j, 2] = tx, ty, tz
        # BREAK: the V of Figure 6
        if len_in > TINY:
            ux = (q[j + 1, 0] - q[j, 0]) / len_in
            uy = (q[j + 1, 1] - q[j, 1]) / len_in
            uz = (q[j + 1, 2] - q[j, 2]) / len_in
        else:
            ux, uy, uz = 0.0, 0.0, 0.0
        l1_in = min(l1, v_max * (times[j + 1] - times[j]) / 3.0)
        a = min(max(intensity[j + 1] / 120.0, 0.0), 1.0)
        cx, cy, cz = q[j + 1, 0], q[j + 1, 1], q[j + 1, 2]
        # P2 = (1 - a) G1 + a G2, G1 = P0 - L1 u, G2 = P0 + L2 up
        px = (1.0 - a) * (cx - ux * l1_in) + a * (cx + 0.0 * l2)
        py = (1.0 - a) * (cy - uy * l1_in) + a * (cy + 1.0 * l2)
        pz = (1.0 - a) * (cz - uz * l1_in) + a * (cz + 0.0 * l2)
        wx, wy, wz = px - cx, py - cy, pz - cz
        rx, ry, rz = out_dir[j + 1] * abs(wx) * bounce, wy * bounce, wz * bounce
        rebound[j, 0], rebound[j, 1], rebound[j, 2] = rx, ry, rz
        brk = shapes[j + 1] == 1
        is_break[j] = brk
        if brk:
            ctrl[j, 2, 0], ctrl[j, 2, 1], ctrl[j, 2, 2] = px, py, pz
            ctrl[j + 1, 1, 0], ctrl[j + 1, 1, 1], ctrl[j + 1, 1, 2] = cx + rx, cy + ry, cz + rz
        else:
            s_in, s_out = len_in / 3.0, len_out / 3.0
            ctrl[j, 2, 0], ctrl[j, 2, 1], ctrl[j, 2, 2] = cx - tx * s_in, cy - ty * s_in, \
                cz - tz * s_in
            ctrl[j + 1, 1, 0], ctrl[j + 1, 1, 1], ctrl[j + 1, 1, 2] = cx + tx * s_out, \
                cy + ty * s_out, cz + tz * s_out


@kernel
def _chord_length(q: np.ndarray, k: int) -> float:
    dx, dy, dz = q[k + 1, 0] - q[k, 0], q[k + 1, 1] - q[k, 1], q[k + 1, 2] - q[k, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def in_reach(ctrl: np.ndarray, basis: np.ndarray, centre: np.ndarray, radius: float,
             margin: float) -> bool:
    """Whether every piece of ``ctrl`` (n, 4, 3), sampled at the Bernstein
    weights ``basis`` (samples, 4), lies within ``margin`` of the sphere."""
    for i in range(ctrl.shape[0]):
        for m in range(basis.shape[0]):
            b0, b1, b2, b3 = basis[m, 0], basis[m, 1], basis[m, 2], basis[m, 3]
            dx = b0 * ctrl[i, 0, 0] + b1 * ctrl[i, 1, 0] + b2 * ctrl[i, 2, 0] \
                + b3 * ctrl[i, 3, 0] - centre[0]
            dy = b0 * ctrl[i, 0, 1] + b1 * ctrl[i, 1, 1] + b2 * ctrl[i, 2, 1] \
                + b3 * ctrl[i, 3, 1] - centre[1]
            dz = b0 * ctrl[i, 0, 2] + b1 * ctrl[i, 1, 2] + b2 * ctrl[i, 2, 2] \
                + b3 * ctrl[i, 3, 2] - centre[2]
            if not math.sqrt(dx * dx + dy * dy + dz * dz) / radius <= margin:
                return False
    return True


@kernel
def reach_bisected(points: np.ndarray, y_mid: float, skip_lead: bool, times: np.ndarray,
                   shapes: np.ndarray, intensity: np.ndarray, out_dir: np.ndarray,
                   tan0: np.ndarray, off0: np.ndarray, l1: float, l2: float, bounce: float,
                   v_max: float, basis: np.ndarray, centre: np.ndarray, radius: float,
                   margin: float, lo: float, steps: int) -> float:
    """The largest y factor in [lo, 1) whose chain is in reach, by ``steps``
    bisection steps (after the try at 1 failed). ``points`` (m + 2, 3): the
    hand, the keyframes, the sweep's end; the keyframes' and the end's heights
    are pulled toward ``y_mid`` by the factor (keyframes.rescaled), the hand's
    stays; ``skip_lead``: the first keyframe is the hand (no lead-in)."""
    total = points.shape[0]
    q = np.empty((total, 3))
    first = 1 if skip_lead else 0
    n = total - 1 - first
    ctrl = np.empty((max(n, 0), 4, 3))
    inner = max(n - 1, 0)
    tan, rebound = np.empty((inner, 3)), np.empty((inner, 3))
    is_break = np.empty(inner, dtype=np.bool_)
    hi = 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        q[0, 0], q[0, 1], q[0, 2] = points[0, 0], points[0, 1], points[0, 2]
        for k in range(1, total):
            q[k, 0], q[k, 2] = points[k, 0], points[k, 2]
            q[k, 1] = y_mid + mid * (points[k, 1] - y_mid)
        if skip_lead:
            q[1, 0], q[1, 1], q[1, 2] = points[0, 0], points[0, 1], points[0, 2]
        chain_into(q[first:], times, shapes, intensity, out_dir, tan0, off0, l1, l2, bounce,
                   v_max, ctrl, tan, rebound, is_break)
        if in_reach(ctrl, basis, centre, radius, margin):
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def speed_room(t_a: np.ndarray, t_b: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
               hold: np.ndarray, times: np.ndarray, dt: float, brake: np.ndarray, window: int,
               speed_max: float, accel_max: float, share: float) -> float:
    """How much room the pieces from ``t_a`` to ``t_b`` (in time order; those
    shorter than MIN_DUR dropped, as timeline.make_pieces does) leave under
    the limits: ``share`` times the smaller of ``speed_max`` over the peak
    speed and ``accel_max`` over the peak acceleration, the velocity's change
    across ``window`` samples where ``brake`` is False, sampled at ``times``
    (``dt`` apart). ``hold``: the hand with no piece."""
    keep = np.flatnonzero(t_b - t_a > MIN_DUR)
    n = len(keep)
    t0, dur = t_a[keep], t_b[keep] - t_a[keep]
    c, p = ctrl[keep], prof[keep]
    arc = np.empty((n, ARC_SAMPLES + 1))
    for i in range(n):
        arc_row(c, i, arc[i])
    count = len(times)
    pos = np.empty((count, 3))
    for k in range(count):
        if n == 0:
            pos[k, 0], pos[k, 1], pos[k, 2] = hold[0], hold[1], hold[2]
        else:
            pos[k, 0], pos[k, 1], pos[k, 2] = pieces_point(t0, dur, c, p, arc, 0, n, times[k])
    v = np.empty((max(count - 1, 0), 3))
    peak_v = 0.0
    for k in range(count - 1):
        vx = (pos[k + 1, 0] - pos[k, 0]) / dt
        vy = (pos[k + 1, 1] - pos[k, 1]) / dt
        vz = (pos[k + 1, 2] - pos[k, 2]) / dt
        v[k, 0], v[k, 1], v[k, 2] = vx, vy, vz
        peak_v = max(peak_v, math.sqrt(vx * vx + vy * vy + vz * vz))
    peak_a = 0.0
    for k in range(count - 1 - window):
        if brake[k]:
            continue
        ax, ay, az = v[k + window, 0] - v[k, 0], v[k + window, 1] - v[k, 1], \
            v[k + window, 2] - v[k, 2]
        peak_a = max(peak_a, math.sqrt(ax * ax + ay * ay + az * az) / (window * dt))
    return share * min(speed_max / max(peak_v, 1e-9), accel_max / max(peak_a, 1e-9))


@kernel
def right_rows(ctrl: np.ndarray, times: np.ndarray, kinds: np.ndarray, end_kinds: np.ndarray,
               next_starts: np.ndarray, start_kind: int, skip_lead: bool, held: bool,
               turn_in: bool, hold_s: float, end_point: np.ndarray, ready: np.ndarray,
               end_time: float, ease_s: float, speed_max: float, arm: float,
               profiles: np.ndarray, calm: np.ndarray, consts: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                          np.ndarray]:
    """A right-hand part's rows before the long silences and the time order
    (planner._right_rows says what they are): starts, ends, controls and
    profiles (2 n + 1: n holds, the n pieces of ``ctrl``, the tail to
    ``ready``), and per piece whether it follows a rest and its duration.

    ``kinds``, ``end_kinds``, ``next_starts``: per keyframe, its kind (0
    regular, 1 beat, 2 rest), how the piece into it ends and how the next
    starts; ``profiles`` (2, 3, 4) the profile by start and end kind; ``calm``
    a hold's and the tail's profile; ``consts``: HOLD_SHARE, MIN_HOLD_S,
    MIN_HOLD_SHARE, PEAK_RATIO, REST_HOLD_FROM_S, REST_MOVE_S, BREATH."""
    hold_share, min_hold_s, min_hold_share, peak_ratio = consts[0], consts[1], consts[2], \
        consts[3]
    rest_hold_from_s, rest_move_s, breath = consts[4], consts[5], consts[6]
    n = ctrl.shape[0]
    off = 0 if skip_lead else 1
    m = max(0, min(len(kinds), n - off))            # keyframes that start a piece
    starts = np.full(n, 1)                          # from rest ...
    ends = np.full(n, 2)                            # ... the last piece settles at the sweep's end
    starts[0] = start_kind
    for k in range(len(kinds)):
        if off + k - 1 >= 0:
            ends[off + k - 1] = end_kinds[k]
        if off + k < n:
            starts[off + k] = next_starts[k]
    if skip_lead:
        starts[0] = start_kind
    t_a, t_b = np.empty(2 * n + 1), np.empty(2 * n + 1)
    pieces, prof = np.empty((2 * n + 1, 4, 3)), np.empty((2 * n + 1, 4))
    after_rest, dur = np.zeros(n, dtype=np.bool_), np.empty(n)
    lift = breath * arm
    for i in range(n):
        d = times[i + 1] - times[i]
        dur[i] = d
        after_beat = held if i == 0 else False
        if off <= i < off + m:
            after_beat = after_beat or kinds[i - off] == 1
            after_rest[i] = kinds[i - off] == 2
        if i == 0:
            after_rest[0] = after_rest[0] or (not skip_lead and turn_in)
        dx, dy, dz = ctrl[i, 3, 0] - ctrl[i, 0, 0], ctrl[i, 3, 1] - ctrl[i, 0, 1], \
            ctrl[i, 3, 2] - ctrl[i, 0, 2]
        move = peak_ratio * math.sqrt(dx * dx + dy * dy + dz * dz) / speed_max
        hold = min(min(hold_s, hold_share * d), max(0.0, d - move))
        hold = max(hold, min(min_hold_s, min_hold_share * d)) if after_beat else 0.0
        resting = after_rest[i] and d > rest_hold_from_s
        if resting:
            hold = max(hold, d - max(rest_move_s, 0.3 * d))
        t_a[i], t_b[i] = times[i], times[i] + hold
        t_a[n + i], t_b[n + i] = times[i] + hold, times[i + 1]
        for c in range(4):
            prof[i, c] = calm[c]
            prof[n + i, c] = profiles[starts[i], ends[i], c]
            for e in range(3):
                pieces[i, c, e] = ctrl[i, 0, e]
                pieces[n + i, c, e] = ctrl[i, c, e]
        if resting:
            pieces[i, 1, 1] += lift
            pieces[i, 2, 1] += lift
    last = 2 * n
    t_a[last], t_b[last] = end_time, end_time + ease_s
    for e in range(3):
        pieces[last, 0, e] = end_point[e]
        pieces[last, 1, e] = end_point[e] + (ready[e] - end_point[e]) / 3
        pieces[last, 2, e] = ready[e] - (ready[e] - end_point[e]) / 3
        pieces[last, 3, e] = ready[e]
    for c in range(4):
        prof[last, c] = calm[c]
    return t_a, t_b, pieces, prof, after_rest, dur
