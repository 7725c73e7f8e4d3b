"""The motion planner (paper V, Figure 8; docs/DESIGN.md §4): segments in, a motion
plan out (live/motion/motion_plan.py), sampled at any time as body targets
for the IK.

``plan_segment(segment, state, params, rig)`` is pure and needs only the
segment and the state the previous segment left (where the hand is and how
it leaves, the sweep direction, the head's and torso's last extremes).

How a segment's right-hand part runs: from the hand's position at the last
keyframe of the segment before (or from the ready pose after a silence), a
lead-in piece reaches the first keyframe, at the end of the sweep, where the
hand turns; then one piece per note; then a provisional tail to the sweep's
end and back to the ready pose, which the next segment's part supersedes.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from live.body.rig import Rig
from live.motion import fits
from live.motion.expression import expression, shaped, varied
from live.motion.gestures import nods, settle_tail, sways
from live.motion.keyframes import Keyframes, Kind, narrowed, plan_keyframes, rescaled
from live.motion.left_part import left_part
from live.motion.motion_plan import MotionPlan, MotionState, SegmentPlan
from live.motion.params import MotionParams
from live.motion.reach import (
    CHECK_BASIS,
    FIT_STEPS,
    MARGIN,
    BodyFrame,
    body_frame,
    curve_in_reach,
    fit_factor,
)
from live.motion.speed_profiles import End, Start, profile_table, profiles
from live.motion.style import styled
from live.motion.timeline import (
    Extremes,
    make_pieces,
)
from live.motion.trajectory import (
    Leave,
    Shape,
    ShapeParams,
    chain_controls,
    shrink_toward_chords,
)
from live.segmentation.dp import Segment

MIN_LEAD_S = 0.002    # a lead-in shorter than this is dropped: the first keyframe is the hand
HOLD_SHARE = 0.7      # the hold after a beat takes at most this share of the next piece
MIN_HOLD_S, MIN_HOLD_SHARE = 0.017, 0.3  # the shortest hold at a beat (a 60 fps frame), whatever the speed
PEAK_RATIO = 2.5      # a piece's peak speed over its mean (beat profiles brake hard)
MIN_FACTOR = 0.02     # below this y factor a trajectory's reach problem is in x: shrink instead
MIN_AMPLITUDE = 0.05  # the smallest a segment is played to meet the speed limits
MIN_WIDTH = 0.3       # ... but its sweep keeps this share of its width: the alternation reads
WIDTH_EXP = 0.5       # ... and narrows less than its heights and V's shrink (amp ** this): the sweep across is slow
AMP_AIM = 0.985       # the amplitude fit aims its peak at this share of the limit
AMP_TRIES = 4         # steps down from there if the peak's line missed
AMP_SAFETY = 0.97     # the first guess: the limit's ratio to the peak, a little under
REST_HOLD_FROM_S = 1.2  # a rest longer than this holds the hand (and breathes) ...
REST_MOVE_S = 0.6     # ... until this long (or 30% of it) before the next note
BREATH = 0.02         # the breath's control height over a held rest (arm lengths; ~1.5 cm rise)
LONG_REST_S = 5.0     # a rest longer than this (every part silent: no other part leads) ...
                      # (above midi.follow_gap_s, 4 s, by a margin: a shorter melody rest may
                      # be one where the band plays on, which following leaves a rest)
SETTLE_S = 1.5        # ... lowers the hand to its low rest over this (eased; the idle breathes on) ...
PREP_BEATS = 1.0      # ... and it rises again in a preparation this many beats before the entry
PREP_S = (0.5, 1.5)   # ... which lasts within these (seconds: a human speed at any tempo)
PREP_LIFT = 0.12      # the preparation rises this far above the entry before it falls into it (arm lengths)
SPEED_FPS = 240.0     # the speed limits are checked at this sampling rate
ACCEL_WINDOW = 4      # ... the acceleration as the velocity's change over this many samples
SHIFT_TOL_S = 0.03    # a phrase boundary this close before weight_shift_s counts as at it (stance.py)
LIMIT_SHARE = 0.93    # ... against this share of them: other sampling phases and the sway add a little

# what fits.right_rows reads of the constants above, in its order
_ROW_CONSTS = np.array([HOLD_SHARE, MIN_HOLD_S, MIN_HOLD_SHARE, PEAK_RATIO, REST_HOLD_FROM_S,
                        REST_MOVE_S, BREATH])
# a hold's and the provisional tail's profile: from rest, settling
_CALM = profiles(np.array([Start.FROM_REST]), np.array([End.SETTLE]), 0.1, 1.0)[0]

# A right-hand part before it is made Pieces: starts, ends, controls, profiles.
Rows = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

# Per keyframe kind: (shape, how the piece into it ends, how the next one starts).
KIND_MOTION = {
    Kind.REGULAR: (Shape.SMOOTH, End.CRUISE, Start.CRUISE),
    Kind.BEAT: (Shape.BREAK, End.STOP, Start.FROM_REST),
    Kind.REST: (Shape.BREAK, End.SETTLE, Start.FROM_REST),
}
# The turn at a sweep's end breaks the slope whatever the note (paper IV.B:
# the turning point has discontinuous velocity), so the hand slows into it.
TURN_MOTION = {
    Kind.REGULAR: (Shape.BREAK, End.SETTLE, Start.FROM_REST),
    Kind.BEAT: (Shape.BREAK, End.STOP, Start.FROM_REST),
    Kind.REST: (Shape.BREAK, End.SETTLE, Start.FROM_REST),
}


def _lead_in(segment: Segment, state: MotionState, frame: BodyFrame,
             params: MotionParams) -> tuple[np.ndarray, float, Leave, Start, bool]:
    """Where and when the part starts, how it leaves there, and whether the
    first keyframe is a turn (the hand arrives from the previous sweep)."""
    if state.hand is None or _from_rest(segment.start_s, state, params):
        # From the ready pose: the previous tail took the hand there.
        ready = frame.neutral_right if state.ready is None else state.ready
        return ready, part_start(segment.start_s, state, params), Leave.straight(), \
            Start.FROM_REST, False
    return state.hand, state.time_s, state.leave, state.start, True


def _from_rest(start_s: float, state: MotionState, params: MotionParams) -> bool:
    gap = start_s - max(state.free_s, state.time_s)
    return state.hand is None or gap > max(params.neutral_gap_s, 2.0 * params.ease_s)


def part_start(start_s: float, state: MotionState, params: MotionParams) -> float:
    """When the hand sets off for a segment whose first note is at
    ``start_s``: an ease before it from the ready pose (not before the last
    tail has settled), else from the last keyframe. The live performer must
    plan the segment by then, or its lead-in is cut short."""
    if not _from_rest(start_s, state, params):
        return state.time_s
    free = state.free_s + params.ease_s if state.hand is not None else -math.inf
    return max(start_s - params.ease_s, free, state.time_s)


@dataclass(frozen=True, slots=True)
class _ChainTiming:
    """What a segment's chain keeps whatever its heights and width: the
    points' times, shapes, intensities and sweep directions (made once, not
    at every step of the fits)."""

    times: np.ndarray
    shapes: np.ndarray
    intensity: np.ndarray
    directions: np.ndarray


def _chain_timing(t0: float, kf: Keyframes, motion: Sequence[tuple[Any, ...]], direction: int,
                  skip_lead: bool) -> _ChainTiming:
    times = np.concatenate([[t0], kf.times, [kf.end_time]])
    if skip_lead:
        times = times[1:]
    m = len(kf)
    shapes = [0] * len(times)
    intensity = np.zeros(len(times))
    off = 0 if skip_lead else 1
    for k in range(m):
        shapes[off + k] = motion[k][0]
        intensity[off + k] = kf.intensity[k]
    return _ChainTiming(times, np.array(shapes, dtype=np.int64), intensity,
                        np.full(len(times), float(direction)))


def _controls(q0: np.ndarray, kf: Keyframes, timing: _ChainTiming, first: Leave,
              sp: ShapeParams, skip_lead: bool) -> tuple[np.ndarray, np.ndarray, Sequence[Leave]]:
    points = np.vstack([q0[None], kf.points, kf.end_point[None]])
    if skip_lead:
        points[1] = q0               # no time to travel: the first keyframe is the hand
        points = points[1:]
    ctrl, leaves = chain_controls(points, timing.times, timing.shapes, timing.intensity,
                                  timing.directions, first, sp)
    return ctrl, timing.times, leaves


def plan_segment(segment: Segment, state: MotionState, params: MotionParams,
                 rig: Rig, index: int | None = None) -> tuple[SegmentPlan, MotionState]:
    """Plan one segment from the state the previous one left."""
    # Dynamics and phrase scale the params this segment is planned with; the
    # fits below (reach, contact, speed) then keep the limits whatever they ask.
    # The ready pose stays the unshaped one: the body rests there between parts.
    # The auto style first lays the style the music so far asks for over them.
    params, style_state, style = styled(params, state.style, segment.notes, segment.start_s,
                                        segment.end_s)
    expr = expression(segment.notes, segment.start_s, segment.end_s, state.rhythm.level,
                      state.rhythm.mean_level, params, state.rhythm.phrases)
    given, ready = params, body_frame(rig, params).neutral_right
    params = varied(shaped(params, expr), state.segments)
    state = replace(state, rhythm=replace(state.rhythm, level=expr.level, mean_level=expr.mean,
                                                    phrases=expr.phrases))
    frame = replace(body_frame(rig, params), neutral_right=ready)
    direction = state.direction
    notes = segment.notes
    kf = plan_keyframes(notes, segment.start_s, segment.end_s, direction, frame,
                        params.y_scale, params.rest_dip, params.grace_s)
    q0, t0, first, start_kind, turn = _lead_in(segment, state, frame, params)
    skip_lead = segment.start_s - t0 < MIN_LEAD_S
    table = [KIND_MOTION[Kind(int(k))] for k in kf.kinds]
    if turn:
        table[0] = TURN_MOTION[Kind(int(kf.kinds[0]))]
    arm = frame.arm
    sp = ShapeParams(params.l1 * arm, params.l2 * arm, params.bounce, params.v_max * arm)

    timing = _chain_timing(t0, kf, table, direction, skip_lead)
    beat_s = np.array([4.0 * n_.sixteenth_s for n_ in notes])   # each note's beat (a quarter)
    built: dict[tuple[float, ShapeParams, float], tuple[Any, ...]] = {}

    def build(factor: float, shape: ShapeParams = sp, width: float = 1.0) -> tuple[Any, ...]:
        """Keyframes, controls, times, leaves, and whether the controls are in
        reach; each asked for once (the reach fit's try at 1 is the part's at
        full amplitude)."""
        key = (factor, shape, width)
        if key not in built:
            k = rescaled(kf, frame, factor) if factor != 1.0 else kf
            k = narrowed(k, frame, width, float(q0[0]) if turn else None) if width != 1.0 else k
            ctrl, times, leaves = _controls(q0, k, timing, first, shape, skip_lead)
            built[key] = (k, ctrl, times, leaves,
                          curve_in_reach(ctrl, frame.shoulder, frame.radius))
        return built[key]

    # Figure 8, lines 12-14: a trajectory out of reach rescales the segment's y
    # (the bisection in one kernel: each try's chain rebuilt and checked).
    factor = 1.0 if build(1.0)[4] else fits.reach_bisected(
        np.vstack([q0[None], kf.points, kf.end_point[None]]), frame.y_mid, skip_lead,
        timing.times, timing.shapes, timing.intensity, timing.directions,
        np.ascontiguousarray(first.tangent, dtype=float),
        np.ascontiguousarray(first.offset, dtype=float), sp.l1, sp.l2, sp.bounce, sp.v_max,
        CHECK_BASIS, frame.shoulder, frame.radius, MARGIN, MIN_FACTOR, FIT_STEPS)
    hold_s = params.beat_hold_s

    def part(amp: float, width: float | None = None) -> tuple[Any, ...]:
        """The right hand's pieces with the segment's amplitude (heights and
        the V's lengths) scaled by ``amp``, its sweep's width by ``width``
        (default: as much, down to MIN_WIDTH)."""
        shape = ShapeParams(sp.l1 * amp, sp.l2 * amp, sp.bounce, sp.v_max)
        kf2, ctrl, times, leaves, in_reach = build(
            factor * amp, shape, max(MIN_WIDTH, amp ** WIDTH_EXP) if width is None else width)
        if skip_lead:
            kf2 = _with_first(kf2, q0)
        shrunk = False
        if not in_reach:
            # Out of reach in x (a tangent overshooting the sweep): straighten the
            # offending pieces just enough, which always works (the sphere is convex).
            bad = _outside(ctrl, frame)
            g = fit_factor(lambda g: curve_in_reach(shrink_toward_chords(ctrl, bad, g),
                                                    frame.shoulder, frame.radius))
            ctrl = shrink_toward_chords(ctrl, bad, g)
            shrunk = True
        rows = _right_rows(ctrl, times, kf2, table, skip_lead, start_kind, state.at_beat
                           and turn, hold_s, frame, params, turn, beat_s)
        return kf2, ctrl, leaves, rows, shrunk

    kf2, ctrl, leaves, rows, shrunk = part(1.0)
    # Human speeds: a segment whose wrist would move faster than the limits
    # (bursts of short notes with leaps) is played smaller, never faster or shifted.
    check = _speed_check(kf2, t0, params, hold_s, q0)
    room = check(rows)
    if room < 1.0:
        kf2, ctrl, leaves, rows, shrunk = _played_smaller(part, check, room)
    right = make_pieces(rows[0], rows[1], rows[2], rows[3], q0)
    off = 0 if skip_lead else 1

    beats = [(n_.onset_s, n_.intensity) for n_ in notes if n_.is_beat]
    side, shift_s = weight_side(segment.start_s, state, given.weight_shift_s)
    nod_t, nod_v, rhythm = nods(beats, state.rhythm, params, segment.end_s)
    sway_t, sway_v, rhythm = sways(beats, rhythm, state.free_s, params)
    last = len(kf2) - 1
    last_leave = leaves[last + off - 1] if last + off - 1 >= 0 else first
    last_start = table[last][2]
    plan = SegmentPlan(
        index=state.segments if index is None else index, note_start=segment.start,
        start_s=segment.start_s, end_s=segment.end_s, direction=direction,
        keyframes=kf2, y_factor=kf2.y_factor,
        shrunk=shrunk, moved_targets=kf2.moved, chain=ctrl, right=right,
        left=left_part(notes, kf2, segment.start_s, segment.end_s, expr, frame, params, right),
        nod=Extremes(np.array(nod_t), np.array(nod_v)),
        sway=settle_tail(sway_t, sway_v, segment.end_s, params.ease_s), params=given,
        level=expr.level, style=style, weight_side=side, shift_s=shift_s)
    new_state = MotionState(
        time_s=float(kf2.times[-1]), hand=kf2.points[-1],
        leave=last_leave, start=last_start, at_beat=bool(kf2.kinds[-1] == Kind.BEAT),
        free_s=segment.end_s, ready=frame.neutral_right,
        direction=-direction, rhythm=rhythm, segments=state.segments + 1, style=style_state,
        weight_side=side, shift_s=shift_s)
    return plan, new_state


def weight_side(start_s: float, state: MotionState, period_s: float) -> tuple[float, float]:
    """The leg a segment starting at ``start_s`` puts the weight on (+1 the
    left, -1 the right) and when the weight last moved (live/motion/stance.py):
    the first segment stands on the left; a later one moves it to the other
    leg if at least ``period_s`` (``weight_shift_s``) have passed since it last
    moved (less SHIFT_TOL_S: music on a beat grid puts a boundary exactly
    there, and rounding must not decide). Only time differences count, so a
    clock with another origin (the live daemon's) shifts at the same segments."""
    if state.shift_s == -math.inf:
        return 1.0, start_s
    if start_s - state.shift_s >= max(period_s, 1e-3) - SHIFT_TOL_S:
        return -state.weight_side, start_s
    return state.weight_side, state.shift_s


def _played_smaller(part: Callable[..., tuple[Any, ...]], check: Callable[[Rows], float],
                    room: float) -> tuple[Any, ...]:
    """Pieces at the largest amplitude that keeps the limits, about.

    A piece's peak speed grows about linearly with the amplitude (plus the
    sweep's own x motion, which does not scale), so the peak over the limit,
    ``1 / room``, is a line in the amplitude: one try under the first guess
    gives the line, whose crossing just under the limit is the answer. The
    answer is a smooth function of the notes (a millisecond of timing moves
    it a little, never by a step), so the daemon's jittered notes give the
    offline gesture; only if the line misses does it step down."""
    over_1 = 1.0 / room
    guess = max(MIN_AMPLITUDE, room * AMP_SAFETY)
    over_g = 1.0 / max(check(part(guess)[3]), 1e-9)
    slope = (over_1 - over_g) / (1.0 - guess) if guess < 1.0 else 0.0
    amp = guess + (AMP_AIM - over_g) / slope if slope > 1e-9 else guess * AMP_AIM / over_g
    amp = min(1.0, max(MIN_AMPLITUDE, amp))
    for _ in range(AMP_TRIES):
        cand = part(amp)
        over = 1.0 / max(check(cand[3]), 1e-9)
        if over <= 1.0:
            return cand
        if amp <= MIN_AMPLITUDE:
            break
        amp = max(MIN_AMPLITUDE, amp * AMP_AIM / over)
    # Still too fast at its smallest (a burst of very short notes right after
    # a turn): the sweep narrows below MIN_WIDTH toward where the hand is.
    width = MIN_WIDTH
    for _ in range(AMP_TRIES):
        width = max(MIN_AMPLITUDE, width * AMP_AIM / over)
        cand = part(MIN_AMPLITUDE, width)
        over = 1.0 / max(check(cand[3]), 1e-9)
        if over <= 1.0 or width <= MIN_AMPLITUDE:
            break
    return cand


def _right_rows(ctrl: np.ndarray, times: np.ndarray, kf2: Keyframes,
                table: Sequence[tuple[Any, ...]], skip_lead: bool, start_kind: Start, held: bool,
                hold_s: float, frame: BodyFrame, params: MotionParams, turn_in: bool = False,
                beat_s: np.ndarray | None = None) -> Rows:
    """The right hand's pieces as rows (starts, ends, controls, profiles) in
    time order, what ``make_pieces`` makes Pieces of (the speed check reads
    them as they are)."""
    n = len(ctrl)
    off = 0 if skip_lead else 1
    # The kernel lays out the rows: after each keyframe a still piece (its
    # hold), then the piece to the next, then the provisional tail back to the
    # ready pose after the segment's end. The ictus: after a beat the hand
    # rests before it sets off from rest, ``beat_hold_s`` (two output frames),
    # so a viewer sampling at the output rate sees the stop even when the next
    # note is very close, but never so long that the move left after it must
    # outrun the speed limit (its peak is about PEAK_RATIO times its mean
    # speed), and at least a moment (MIN_HOLD_S), so the stop reads even at
    # 240 fps. A long rest (REST_HOLD_FROM_S) holds the hand where it is and
    # breathes, then moves on late (not a slow drift across the sweep for the
    # rest's length); so does the lead-in from a long last note or rest of
    # the segment before.
    t_a, t_b, pieces, kinds, after_rest, dur = fits.right_rows(
        ctrl, times, kf2.kinds, np.array([row[1] for row in table], dtype=np.int64),
        np.array([row[2] for row in table], dtype=np.int64), int(start_kind), skip_lead, held,
        turn_in, float(hold_s), kf2.end_point, frame.neutral_right, kf2.end_time,
        float(params.ease_s), float(params.wrist_speed_max), frame.arm,
        profile_table(params.stop_fraction, params.accel), _CALM, _ROW_CONSTS)
    # A long silence: the hand settles to its low rest, stays (the idle
    # breathes), and rises in a preparation a beat before the entry.
    silent = np.flatnonzero(after_rest & (dur > LONG_REST_S)) if frame.low_right is not None \
        else np.zeros(0, dtype=int)
    if len(silent):
        beats = np.full(n, 0.5) if beat_s is None else \
            np.concatenate([[beat_s[0]] * off, beat_s])[:n]
        settle, wait, prep = _long_rest(ctrl[silent], times[silent], times[silent + 1],
                                        beats[silent], frame, params)
        keep = np.ones(len(pieces), dtype=bool)
        keep[silent] = keep[n + silent] = False       # the hold and the move they replace
        t_a = np.concatenate([t_a[keep], settle[0], wait[0], prep[0]])
        t_b = np.concatenate([t_b[keep], settle[1], wait[1], prep[1]])
        pieces = np.concatenate([pieces[keep], settle[2], wait[2], prep[2]])
        kinds = np.vstack([kinds[keep], np.tile(_CALM, (2 * len(silent), 1)),
                           kinds[n + silent]])
    order = np.argsort(t_a, kind="stable")
    return t_a[order], t_b[order], pieces[order], kinds[order]


def _long_rest(ctrl: np.ndarray, t0: np.ndarray, t1: np.ndarray, beat_s: np.ndarray,
               frame: BodyFrame, params: MotionParams) -> tuple[tuple[np.ndarray, ...], ...]:
    """(t_a, t_b, controls) of the settle, the wait and the preparation that
    replace each long silence's pieces ``ctrl`` (k, 4, 3) from ``t0`` to ``t1``:
    down to the low rest over SETTLE_S, still there, then up from it and over
    into the entry (the piece's end) from above, starting about a beat before."""
    assert frame.low_right is not None
    low = np.broadcast_to(frame.low_right, ctrl[:, 0].shape)
    start, entry = ctrl[:, 0], ctrl[:, 3]
    lift = np.array([0.0, PREP_LIFT * frame.arm, 0.0])
    down = np.stack([start, start + (low - start) / 3.0, low - (low - start) / 3.0, low], axis=1)
    still = np.repeat(low[:, None], 4, axis=1)
    up = np.stack([low, low + 0.5 * (entry + lift - low), entry + lift, entry], axis=1)
    # A beat, but never so short that the rise must outrun the speed limit
    # (the control polygon bounds the path; its peak is PEAK_RATIO times the
    # mean speed): "played smaller" does not shrink it, it has no notes.
    path = np.linalg.norm(np.diff(up, axis=1), axis=-1).sum(axis=1)
    prep_s = np.maximum(np.clip(PREP_BEATS * beat_s, *PREP_S),
                        PEAK_RATIO * path / (LIMIT_SHARE * params.wrist_speed_max))
    down_end = t0 + SETTLE_S
    up_start = np.maximum(down_end, t1 - prep_s)
    return ((t0, down_end, down), (down_end, up_start, still), (up_start, t1, up))


def _speed_check(kf: Keyframes, t0: float, params: MotionParams, hold_s: float,
                 hold: np.ndarray) -> Callable[[Rows], float]:
    """How much room a part's rows leave under the limits: the smaller of
    ``wrist_speed_max`` over the peak wrist speed and ``wrist_accel_max`` over
    the peak acceleration outside the fall into each beat (the ictus,
    ``ictus_brake_s``), sampled at SPEED_FPS from ``t0`` to the segment's end
    (>= 1: within the limits; the kernel ``fits.speed_room``, on the rows as
    ``make_pieces`` would take them, ``hold`` the hand with none).

    The acceleration is the change of velocity across ACCEL_WINDOW samples
    (one 60 fps frame), not a second difference of neighbours: where pieces
    meet, the velocity may turn within a sample, and a neighbour difference
    reads that as anything from nothing to a spike depending on where the
    samples fall, so a millisecond of note timing would change the gesture's
    size. The windowed change reads the same whatever the phase."""
    dt = 1.0 / SPEED_FPS
    times = np.arange(t0, kf.end_time + dt, dt)
    beats = kf.times[kf.kinds == Kind.BEAT]
    w = ACCEL_WINDOW
    mid = 0.5 * (times[1:-w] + times[w + 1:])       # the windows' centres
    brake = np.zeros(len(mid), dtype=bool)
    for tb in beats:
        brake |= (mid > tb - params.ictus_brake_s) & (mid < tb + hold_s + dt)
    hold = np.ascontiguousarray(hold, dtype=float)

    def check(rows: Rows) -> float:
        t_a, t_b, ctrl, prof = rows
        return float(fits.speed_room(t_a, t_b, ctrl, prof, hold, times, dt, brake, w,
                                     params.wrist_speed_max, params.wrist_accel_max,
                                     LIMIT_SHARE))
    return check


def _with_first(kf: Keyframes, q0: np.ndarray) -> Keyframes:
    pts = kf.points.copy()
    pts[0] = q0
    return replace(kf, points=pts)


def _outside(ctrl: np.ndarray, frame: BodyFrame) -> np.ndarray:
    return np.array([not curve_in_reach(c[None], frame.shoulder, frame.radius) for c in ctrl])


def plan_song(segments: Iterable[Segment], rig: Rig,
              params: MotionParams | Callable[[int, Segment], MotionParams],
              state: MotionState | None = None) -> MotionPlan:
    """Plan every segment in order (``params`` may vary per segment)."""
    choose = params if callable(params) else (lambda _k, _s: params)
    state = state or MotionState()
    empty: MotionPlan | None = None
    planned: list[SegmentPlan] = []
    for k, seg in enumerate(segments):
        p = choose(k, seg)
        if empty is None:
            empty = MotionPlan.empty(rig, p)
        sp, state = plan_segment(seg, state, p, rig, index=k)
        planned.append(sp)
    if empty is None:
        empty = MotionPlan.empty(rig, params if isinstance(params, MotionParams) else MotionParams())
    return empty.appended(*planned)     # made once: a plan derives its tables when made
