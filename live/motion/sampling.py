"""The sampling kernels: where a timeline's parts put a hand or an angle at
one time, and the plan's six target rows at one time (docs/DESIGN.md §4.7).

Each sampler is one scalar function of one time over the plain arrays the
records hold; sampling many times is a loop calling it, so the live frame
(one call) and an offline render (the loop) run the same arithmetic. The
arithmetic is the vectorised numpy one these replace: Newton inversion of a
piece's time cubic (``bezier.invert_cubic_1d``), its arc cubic
(``speed_profiles.arc_share``), the arc-length table's linear interpolation,
then the Bezier point; a smoothstep between extremes.

A *line* is a Timeline's parts laid end to end: ``starts`` (P,) each part's
start, ``offsets`` (P + 1,) where its rows begin in the concatenated arrays.
At time t the last part that has started rules (the first, before any has);
before its first piece a part holds that piece's start; a part with no
pieces holds its ``holds`` row.
"""
from __future__ import annotations

import math

import numpy as np

from live.jit import kernel
from live.motion.bezier import ARC_SAMPLES, NEWTON_STEPS

# the idle's constants (live/motion/idle.py passes them in, as floats)


@kernel
def bisect_right(a: np.ndarray, x: float, lo: int, hi: int) -> int:
    """The first index in a[lo:hi] (sorted) whose entry is above ``x``."""
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@kernel
def clip01(x: float) -> float:
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@kernel
def piece_point(ctrl: np.ndarray, prof: np.ndarray, arc: np.ndarray, i: int,
                x: float) -> tuple[float, float, float]:
    """Piece ``i`` at time share ``x`` in [0, 1]: the arc share its profile
    reaches, the parameter the arc table gives that share, the point there."""
    t1, s1, t2, s2 = prof[i, 0], prof[i, 1], prof[i, 2], prof[i, 3]
    v = x
    c21, c2_end = t2 - t1, 1.0 - t2
    for _ in range(NEWTON_STEPS):
        w = 1.0 - v
        w3, vv = 3.0 * w, v * v
        value = w3 * w * v * t1 + w3 * v * v * t2 + vv * v
        slope = 3.0 * (w * w * t1 + 2.0 * w * v * c21 + vv * c2_end)
        v = clip01(v - (value - x) / slope)
    w = 1.0 - v
    sigma = 3.0 * w * w * v * s1 + 3.0 * w * v * v * s2 + v * v * v
    k = arc.shape[1] - 1
    j = bisect_right(arc[i], sigma, 0, k + 1) - 1
    j = 0 if j < 0 else (k - 1 if j > k - 1 else j)
    lo, hi = arc[i, j], arc[i, j + 1]
    frac = clip01((sigma - lo) / (hi - lo if hi > lo else 1.0))
    u = (j + frac) / k
    w = 1.0 - u
    b0, b1, b2, b3 = w * w * w, 3.0 * w * w * u, 3.0 * w * u * u, u * u * u
    return (b0 * ctrl[i, 0, 0] + b1 * ctrl[i, 1, 0] + b2 * ctrl[i, 2, 0] + b3 * ctrl[i, 3, 0],
            b0 * ctrl[i, 0, 1] + b1 * ctrl[i, 1, 1] + b2 * ctrl[i, 2, 1] + b3 * ctrl[i, 3, 1],
            b0 * ctrl[i, 0, 2] + b1 * ctrl[i, 1, 2] + b2 * ctrl[i, 2, 2] + b3 * ctrl[i, 3, 2])


@kernel
def piece_at(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
             arc: np.ndarray, i: int, t: float) -> tuple[float, float, float]:
    """Piece ``i`` at time ``t`` (its start before it, its end after it)."""
    return piece_point(ctrl, prof, arc, i, clip01((t - t0[i]) / dur[i]))


@kernel
def pieces_point(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                 arc: np.ndarray, lo: int, hi: int, t: float) -> tuple[float, float, float]:
    """Pieces lo..hi-1 (at least one) at ``t``: the last that has started,
    the first's start before any has."""
    i = bisect_right(t0, t, lo, hi) - 1
    if i < lo:
        return piece_point(ctrl, prof, arc, lo, 0.0)
    return piece_at(t0, dur, ctrl, prof, arc, i, t)


@kernel
def pieces_line_point(starts: np.ndarray, offsets: np.ndarray, holds: np.ndarray,
                      t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                      arc: np.ndarray, t: float) -> tuple[float, float, float]:
    """A line of Pieces parts at ``t``."""
    p = max(bisect_right(starts, t, 0, len(starts)) - 1, 0)
    lo, hi = offsets[p], offsets[p + 1]
    if hi == lo:
        return holds[p, 0], holds[p, 1], holds[p, 2]
    return pieces_point(t0, dur, ctrl, prof, arc, lo, hi, t)


@kernel
def pieces_line_many(starts: np.ndarray, offsets: np.ndarray, holds: np.ndarray,
                     t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                     arc: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``pieces_line_point`` at each of ``times`` (n,): (n, 3)."""
    out = np.empty((len(times), 3))
    for k in range(len(times)):
        out[k, 0], out[k, 1], out[k, 2] = pieces_line_point(starts, offsets, holds, t0, dur,
                                                            ctrl, prof, arc, times[k])
    return out


@kernel
def extremes_value(times: np.ndarray, values: np.ndarray, lo: int, hi: int, t: float) -> float:
    """Extremes lo..hi-1 (at least one) at ``t``: a smoothstep from the last
    one reached to the next; the first before it, the last after it."""
    last = hi - 1
    i = bisect_right(times, t, lo, hi) - 1
    i = lo if i < lo else i
    j = i + 1 if i < last else last
    span = times[j] - times[i]
    x = clip01((t - times[i]) / (span if span > 0.0 else 1.0))
    return values[i] + (values[j] - values[i]) * (x * x * (3.0 - 2.0 * x))


@kernel
def extremes_line_value(starts: np.ndarray, offsets: np.ndarray, times: np.ndarray,
                        values: np.ndarray, t: float) -> float:
    """A line of Extremes parts at ``t``."""
    p = max(bisect_right(starts, t, 0, len(starts)) - 1, 0)
    return extremes_value(times, values, offsets[p], offsets[p + 1], t)


@kernel
def extremes_line_many(starts: np.ndarray, offsets: np.ndarray, times: np.ndarray,
                       values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``extremes_line_value`` at each of ``at`` (n,): (n,)."""
    out = np.empty(len(at))
    for k in range(len(at)):
        out[k] = extremes_line_value(starts, offsets, times, values, at[k])
    return out


@kernel
def arc_row(ctrl: np.ndarray, i: int, out: np.ndarray) -> float:
    """Piece ``i``'s arc-length table into ``out`` (ARC_SAMPLES + 1,), as
    ``bezier.arc_table``: cumulative chords at uniform parameters over the
    length (the identity table for a curve of no length); the length."""
    n = ARC_SAMPLES
    total = 0.0
    out[0] = 0.0
    px, py, pz = ctrl[i, 0, 0], ctrl[i, 0, 1], ctrl[i, 0, 2]
    for m in range(1, n + 1):
        u = m / n
        w = 1.0 - u
        b0, b1, b2, b3 = w * w * w, 3.0 * w * w * u, 3.0 * w * u * u, u * u * u
        x = b0 * ctrl[i, 0, 0] + b1 * ctrl[i, 1, 0] + b2 * ctrl[i, 2, 0] + b3 * ctrl[i, 3, 0]
        y = b0 * ctrl[i, 0, 1] + b1 * ctrl[i, 1, 1] + b2 * ctrl[i, 2, 1] + b3 * ctrl[i, 3, 1]
        z = b0 * ctrl[i, 0, 2] + b1 * ctrl[i, 1, 2] + b2 * ctrl[i, 2, 2] + b3 * ctrl[i, 3, 2]
        dx, dy, dz = x - px, y - py, z - pz
        total += math.sqrt(dx * dx + dy * dy + dz * dz)
        out[m] = total
        px, py, pz = x, y, z
    if total <= 1e-12:
        for m in range(n + 1):
            out[m] = m / n
    else:
        for m in range(1, n + 1):
            out[m] /= total
    return total


@kernel
def arc_tables(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``arc_row`` of every piece: ((n, ARC_SAMPLES + 1), (n,))."""
    n = ctrl.shape[0]
    table = np.empty((n, ARC_SAMPLES + 1))
    length = np.empty(n)
    for i in range(n):
        length[i] = arc_row(ctrl, i, table[i])
    return table, length


@kernel
def gap_weight(g0s: np.ndarray, g1s: np.ndarray, in_s: float, out_s: float,
               t: float) -> tuple[float, float]:
    """The idle's weight at ``t`` in the still stretches (g0s, g1s) and the
    time since its stretch began (0, 0 where it has none): smoothstep in
    over ``in_s`` from the stretch's start, out over ``out_s`` from its end."""
    k = bisect_right(g0s, t, 0, len(g0s)) - 1
    if k < 0:
        return 0.0, 0.0
    g0, g1 = g0s[k], g1s[k]
    if t < g1:
        x = clip01((t - g0) / in_s)
        w = x * x * (3.0 - 2.0 * x)
    elif t < g1 + out_s:
        x = clip01((g1 - g0) / in_s)
        y = clip01((t - g1) / out_s)
        w = x * x * (3.0 - 2.0 * x) * (1.0 - y * y * (3.0 - 2.0 * y))
    else:
        return 0.0, 0.0
    return w, t - g0


@kernel
def idle_point(body_g0: np.ndarray, body_g1: np.ndarray, torso_g0: np.ndarray,
               torso_g1: np.ndarray, consts: np.ndarray, scale: float, arm: float,
               t: float) -> tuple[float, float, float, float, bool]:
    """The idle's (rise, forward, head, roll) at ``t`` and whether it has any
    weight there. ``consts``: IN_S, OUT_S, BREATH_S, BREATH_RISE,
    BREATH_FORWARD, BREATH_HEAD, SHIFT_S, SHIFT_ROLL (live/motion/idle.py)."""
    in_s, out_s, breath_s, rise, forward, head = (consts[0], consts[1], consts[2], consts[3],
                                                  consts[4], consts[5])
    shift_s, shift_roll = consts[6], consts[7]
    w, u = gap_weight(body_g0, body_g1, in_s, out_s, t)
    breath = w * scale * 0.5 * (1.0 - math.cos(2.0 * math.pi * u / breath_s))
    w2, u2 = gap_weight(torso_g0, torso_g1, in_s, out_s, t)
    roll = w2 * scale * shift_roll * math.sin(2.0 * math.pi * u2 / shift_s)
    return (breath * rise * arm, breath * forward * arm, breath * head, roll,
            w > 0.0 or w2 > 0.0)


@kernel
def idle_many(body_g0: np.ndarray, body_g1: np.ndarray, torso_g0: np.ndarray,
              torso_g1: np.ndarray, consts: np.ndarray, scale: float, arm: float,
              times: np.ndarray) -> np.ndarray:
    """``idle_point`` at each of ``times`` (n,): (n, 4)."""
    out = np.empty((len(times), 4))
    for k in range(len(times)):
        a, b, c, d, _ = idle_point(body_g0, body_g1, torso_g0, torso_g1, consts, scale, arm,
                                   times[k])
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = a, b, c, d
    return out


@kernel
def plan_rows_into(out: np.ndarray, t: float,
                   r_starts: np.ndarray, r_offsets: np.ndarray, r_holds: np.ndarray,
                   r_t0: np.ndarray, r_dur: np.ndarray, r_ctrl: np.ndarray, r_prof: np.ndarray,
                   r_arc: np.ndarray,
                   l_starts: np.ndarray, l_offsets: np.ndarray, l_holds: np.ndarray,
                   l_t0: np.ndarray, l_dur: np.ndarray, l_ctrl: np.ndarray, l_prof: np.ndarray,
                   l_arc: np.ndarray,
                   n_starts: np.ndarray, n_offsets: np.ndarray, n_times: np.ndarray,
                   n_values: np.ndarray,
                   s_starts: np.ndarray, s_offsets: np.ndarray, s_times: np.ndarray,
                   s_values: np.ndarray,
                   lifted: bool, f_starts: np.ndarray, f_offsets: np.ndarray, f_times: np.ndarray,
                   f_values: np.ndarray,
                   body_g0: np.ndarray, body_g1: np.ndarray, torso_g0: np.ndarray,
                   torso_g1: np.ndarray, idle_consts: np.ndarray, idle_scale: float,
                   arm: float, pivot_x: float, pivot_y: float, gain: float,
                   lag: float) -> None:
    """A plan's six target rows at ``t`` into ``out`` (6, 3): the right and
    left wrists turned back by the torso's roll about the pivot, the torso
    (0, 0, roll), the head (nod, 0, 0), each hand's lead (live/motion/planner.py
    MotionPlan.sample_rows)."""
    x, y, z = pieces_line_point(r_starts, r_offsets, r_holds, r_t0, r_dur, r_ctrl, r_prof,
                                r_arc, t)
    lx, ly, lz = pieces_line_point(l_starts, l_offsets, l_holds, l_t0, l_dur, l_ctrl, l_prof,
                                   l_arc, t)
    if gain == 0.0:
        for m in range(4, 6):
            out[m, 0], out[m, 1], out[m, 2] = 0.0, 0.0, 0.0
    else:
        # each hand leads toward where its motion of a lag ago would have
        # carried it: 2 p(t - lag) - p(t - 2 lag) - p(t)
        bx, by, bz = pieces_line_point(r_starts, r_offsets, r_holds, r_t0, r_dur, r_ctrl,
                                       r_prof, r_arc, t - lag)
        cx, cy, cz = pieces_line_point(r_starts, r_offsets, r_holds, r_t0, r_dur, r_ctrl,
                                       r_prof, r_arc, t - 2.0 * lag)
        out[4, 0] = gain * (2.0 * bx - cx - x)
        out[4, 1] = gain * (2.0 * by - cy - y)
        out[4, 2] = gain * (2.0 * bz - cz - z)
        bx, by, bz = pieces_line_point(l_starts, l_offsets, l_holds, l_t0, l_dur, l_ctrl,
                                       l_prof, l_arc, t - lag)
        cx, cy, cz = pieces_line_point(l_starts, l_offsets, l_holds, l_t0, l_dur, l_ctrl,
                                       l_prof, l_arc, t - 2.0 * lag)
        out[5, 0] = gain * (2.0 * bx - cx - lx)
        out[5, 1] = gain * (2.0 * by - cy - ly)
        out[5, 2] = gain * (2.0 * bz - cz - lz)
    if lifted:
        y += extremes_line_value(f_starts, f_offsets, f_times, f_values, t)
    roll = extremes_line_value(s_starts, s_offsets, s_times, s_values, t)
    nod = extremes_line_value(n_starts, n_offsets, n_times, n_values, t)
    if idle_scale != 0.0:           # nothing to play: breathe, shift the weight
        rise, forward, head, shift, _ = idle_point(body_g0, body_g1, torso_g0, torso_g1,
                                                   idle_consts, idle_scale, arm, t)
        y += rise
        ly += rise
        z += forward
        lz += forward
        nod += head
        roll += shift
    # Hands hold still in the world while the torso sways: the IK carries
    # wrist targets with the spine, so turn them back by the sway first.
    c, s = math.cos(roll), math.sin(roll)
    dx, dy, ex, ey = x - pivot_x, y - pivot_y, lx - pivot_x, ly - pivot_y
    out[0, 0], out[0, 1], out[0, 2] = pivot_x + (c * dx + s * dy), pivot_y + (-s * dx + c * dy), z
    out[1, 0], out[1, 1], out[1, 2] = pivot_x + (c * ex + s * ey), pivot_y + (-s * ex + c * ey), lz
    out[2, 0], out[2, 1], out[2, 2] = 0.0, 0.0, roll
    out[3, 0], out[3, 1], out[3, 2] = nod, 0.0, 0.0


@kernel
def plan_rows_many(times: np.ndarray,
                   r_starts: np.ndarray, r_offsets: np.ndarray, r_holds: np.ndarray,
                   r_t0: np.ndarray, r_dur: np.ndarray, r_ctrl: np.ndarray, r_prof: np.ndarray,
                   r_arc: np.ndarray,
                   l_starts: np.ndarray, l_offsets: np.ndarray, l_holds: np.ndarray,
                   l_t0: np.ndarray, l_dur: np.ndarray, l_ctrl: np.ndarray, l_prof: np.ndarray,
                   l_arc: np.ndarray,
                   n_starts: np.ndarray, n_offsets: np.ndarray, n_times: np.ndarray,
                   n_values: np.ndarray,
                   s_starts: np.ndarray, s_offsets: np.ndarray, s_times: np.ndarray,
                   s_values: np.ndarray,
                   lifted: bool, f_starts: np.ndarray, f_offsets: np.ndarray, f_times: np.ndarray,
                   f_values: np.ndarray,
                   body_g0: np.ndarray, body_g1: np.ndarray, torso_g0: np.ndarray,
                   torso_g1: np.ndarray, idle_consts: np.ndarray, idle_scale: float,
                   arm: float, pivot_x: float, pivot_y: float, gain: float,
                   lag: float) -> np.ndarray:
    """``plan_rows_into`` at each of ``times`` (n,): (n, 6, 3). One time
    (n = 1) is the live frame."""
    out = np.empty((len(times), 6, 3))
    for k in range(len(times)):
        plan_rows_into(out[k], times[k],
                       r_starts, r_offsets, r_holds, r_t0, r_dur, r_ctrl, r_prof, r_arc,
                       l_starts, l_offsets, l_holds, l_t0, l_dur, l_ctrl, l_prof, l_arc,
                       n_starts, n_offsets, n_times, n_values,
                       s_starts, s_offsets, s_times, s_values,
                       lifted, f_starts, f_offsets, f_times, f_values,
                       body_g0, body_g1, torso_g0, torso_g1, idle_consts, idle_scale, arm,
                       pivot_x, pivot_y, gain, lag)
    return out


@kernel
def pieces_many(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                arc: np.ndarray, hold: np.ndarray, times: np.ndarray) -> np.ndarray:
    """One Pieces at each of ``times`` (n,): (n, 3); ``hold`` with no pieces."""
    out = np.empty((len(times), 3))
    n = len(t0)
    for k in range(len(times)):
        if n == 0:
            out[k, 0], out[k, 1], out[k, 2] = hold[0], hold[1], hold[2]
        else:
            out[k, 0], out[k, 1], out[k, 2] = pieces_point(t0, dur, ctrl, prof, arc, 0, n,
                                                           times[k])
    return out


@kernel
def pieces_one(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
               arc: np.ndarray, hold: np.ndarray, t: float) -> tuple[float, float, float]:
    """One Pieces at ``t``."""
    if len(t0) == 0:
        return hold[0], hold[1], hold[2]
    return pieces_point(t0, dur, ctrl, prof, arc, 0, len(t0), t)


@kernel
def extremes_many(times: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """One Extremes at each of ``at`` (n,): (n,)."""
    out = np.empty(len(at))
    for k in range(len(at)):
        out[k] = extremes_value(times, values, 0, len(times), at[k])
    return out


@kernel
def extremes_one(times: np.ndarray, values: np.ndarray, t: float) -> float:
    return extremes_value(times, values, 0, len(times), t)


@kernel
def joined_controls(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                    arc: np.ndarray, hx: float, hy: float, hz: float,
                    tol: float) -> np.ndarray:
    """``ctrl`` with each piece set off from where the hand is when it
    begins: (hx, hy, hz) for the first, where the piece before (as moved)
    has it for the rest. A piece ``tol`` or more away is moved there and
    bends over to its own end (its inner controls shifted by 2/3 and 1/3)."""
    out = ctrl.copy()
    table = np.empty((1, ARC_SAMPLES + 1))
    moved = False                               # the piece before was moved
    for i in range(len(t0)):
        if i and not moved:
            hx, hy, hz = piece_at(t0, dur, ctrl, prof, arc, i - 1, t0[i])
        elif i:
            before = out[i - 1:i]
            arc_row(before, 0, table[0])
            x = clip01((t0[i] - t0[i - 1]) / dur[i - 1])
            hx, hy, hz = piece_point(before, prof[i - 1:i], table, 0, x)
        sx, sy, sz = hx - out[i, 0, 0], hy - out[i, 0, 1], hz - out[i, 0, 2]
        moved = math.sqrt(sx * sx + sy * sy + sz * sz) >= tol
        if moved:
            for m, share in ((0, 1.0), (1, 2.0 / 3.0), (2, 1.0 / 3.0)):
                out[i, m, 0] += sx * share
                out[i, m, 1] += sy * share
                out[i, m, 2] += sz * share
    return out

