"""The motion planner (paper V, Figure 8; docs/DESIGN.md §4): segments in, a motion
plan out, and the plan sampled at any time as body targets for the IK.

``plan_segment(segment, state, params, rig)`` is pure and needs only the
segment and the state the previous segment left (where the hand is and how
it leaves, the sweep direction, the head's and torso's last extremes). The
live daemon appends each committed segment's plan and samples frame by frame
with ``MotionPlan.sample``; an offline render samples every frame at once with
``sample_many``. Both run the same arithmetic.

How a segment's right-hand part runs: from the hand's position at the last
keyframe of the segment before (or from the ready pose after a silence), a
lead-in piece reaches the first keyframe, at the end of the sweep, where the
hand turns; then one piece per note; then a provisional tail to the sweep's
end and back to the ready pose, which the next segment's part supersedes.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from live.body.ik import BodyTargets
from live.body.rig import Rig
from live.motion import fits, sampling
from live.motion.expression import expression, shaped, varied
from live.motion.gestures import RhythmState, nods, settle_tail, sways
from live.motion.idle import CONSTS as IDLE_CONSTS
from live.motion.idle import TORSO_GAP_S, Stillness, idle_many, still_gaps
from live.motion.keyframes import KIND_NAMES, Keyframes, Kind, narrowed, plan_keyframes, rescaled
from live.motion.left_part import left_part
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
from live.motion.style import Style, StyleState, styled
from live.motion.timeline import (
    Extremes,
    Pieces,
    Timeline,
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
JOIN_TOL = 1e-4       # a left-hand gesture further than this from the hand is moved to it (m)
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


@dataclass(frozen=True, slots=True)
class MotionState:
    """What one segment's plan hands the next. ``hand`` None: at the ready pose."""

    time_s: float = -math.inf       # when the hand is at ``hand`` (the last keyframe)
    hand: np.ndarray | None = None
    leave: Leave = field(default_factory=Leave.straight)
    start: Start = Start.FROM_REST  # how the next piece sets off from ``hand``
    at_beat: bool = False           # ``hand`` is at a beat: the hand holds there a moment
    free_s: float = -math.inf       # the previous segment's end
    ready: np.ndarray | None = None  # where the previous tail put the hand at rest
    direction: int = 1              # sweep direction of the next segment (+1: toward +x)
    rhythm: RhythmState = field(default_factory=RhythmState)
    segments: int = 0               # segments planned so far
    style: StyleState = field(default_factory=StyleState)  # what the auto style has heard
    weight_side: float = 1.0        # the leg the weight is on: +1 the left, -1 the right
    shift_s: float = -math.inf      # when it last moved there (-inf: no segment yet)


@dataclass(frozen=True, slots=True)
class SegmentPlan:
    index: int                      # position of the segment in the plan
    note_start: int                 # the segment's first note index in the piece
    start_s: float
    end_s: float
    direction: int
    keyframes: Keyframes
    y_factor: float                 # Figure 8's rescale (keyframes x trajectory), 1 = none
    shrunk: bool                    # controls pulled toward chords (reach lost in x)
    moved_targets: int              # keyframes the contact check moved off the torso
    chain: np.ndarray               # (pieces, 4, 3) lead-in, one per note, to the sweep's end
    right: Pieces
    left: Pieces
    nod: Extremes
    sway: Extremes
    params: MotionParams            # as given (the level's and variation's sizes laid over them)
    level: float = 0.5              # the segment's loudness level, 0 pp .. 1 ff (expression.py)
    style: Style | None = None      # what the auto style chose (style.py), None for a fixed preset
    weight_side: float = 1.0        # the leg the weight is on: +1 the left, -1 the right (stance.py)
    shift_s: float = -math.inf      # when the weight last moved (a segment's start; stance.py)

    def keyframe_records(self) -> list[dict[str, Any]]:
        kf = self.keyframes
        return [{"t": round(float(t), 6), "x": round(float(p[0]), 6), "y": round(float(p[1]), 6),
                 "z": round(float(p[2]), 6), "note_index": self.note_start + k,
                 "kind": KIND_NAMES[Kind(int(kind))]}
                for k, (t, p, kind) in enumerate(zip(kf.times, kf.points, kf.kinds, strict=True))]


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


# a plan with no lift: an Extremes line the kernel does not read
_NO_LIFT = Timeline((Extremes(np.zeros(1), np.zeros(1)),)).line


@dataclass(frozen=True, slots=True)
class MotionPlan:
    """Segment plans in order and the four timelines they make."""

    rig: Rig
    pivot: np.ndarray                # vl5 at rest: the torso sways about it
    plans: tuple[SegmentPlan, ...]
    right: Timeline
    left: Timeline
    nod: Timeline
    sway: Timeline
    follow: tuple[float, float] = (0.0, 0.1)   # wrist_follow, wrist_lag_s of the latest params
    lift: Timeline | None = None     # live follow: the beat's rebound, added to the right hand's height
    # the quiet idle (live/motion/idle.py): when the body may first idle (the
    # show's start; +inf: not yet), and (its scale, the arm length in m)
    idle_from: float = 0.0
    idle: tuple[float, float] = (0.0, 0.0)
    _pivot_xy: tuple[float, float] = field(init=False, repr=False, compare=False)
    _gaps: Stillness | None = field(init=False, repr=False, compare=False)
    _args: tuple[Any, ...] | None = field(init=False, repr=False, compare=False)
    _limbs: tuple[np.ndarray, np.ndarray] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_pivot_xy", (float(self.pivot[0]), float(self.pivot[1])))
        object.__setattr__(self, "_gaps", None)
        object.__setattr__(self, "_args", None)
        object.__setattr__(self, "_limbs", None)

    def still(self) -> Stillness:
        """Where the body, and where head and torso, have nothing to do
        (computed once per plan, on first use)."""
        gaps = self._gaps
        if gaps is None:
            torso = [(line.starts, line.parts) for line in (self.nod, self.sway)]
            hands = [(line.starts, line.parts) for line in (self.right, self.left, self.lift)
                     if line is not None]
            gaps = Stillness(still_gaps(hands + torso, self.idle_from),
                             still_gaps(torso, self.idle_from, TORSO_GAP_S))
            object.__setattr__(self, "_gaps", gaps)
        return gaps

    def idling_from(self, t: float) -> MotionPlan:
        """This plan, the body free to idle from ``t`` on (a live show's start)."""
        return replace(self, idle_from=t)

    @classmethod
    def empty(cls, rig: Rig, params: MotionParams, idle_from: float = 0.0) -> MotionPlan:
        """A plan with no segments yet: the body holds its ready pose (and
        idles, from ``idle_from`` on)."""
        frame = body_frame(rig, params)
        def still(p: np.ndarray) -> Timeline:
            return Timeline((make_pieces([], [], np.zeros((0, 4, 3)), np.zeros((0, 4)), p),))
        zero = Timeline((Extremes(np.array([-1e9]), np.array([0.0])),))
        return cls(rig, frame.pivot, (), still(frame.neutral_right), still(frame.home_left),
                   zero, zero, (params.wrist_follow, params.wrist_lag_s),
                   idle_from=idle_from, idle=(params.idle, frame.arm))

    def appended(self, plan: SegmentPlan) -> MotionPlan:
        """This plan with one more segment; it rules from its parts' starts on."""
        left = self.left.appended(_joined(self.left, plan.left)) if len(plan.left) else self.left
        return MotionPlan(self.rig, self.pivot, self.plans + (plan,), self.right.appended(plan.right),
                          left, self.nod.appended(plan.nod), self.sway.appended(plan.sway),
                          (plan.params.wrist_follow, plan.params.wrist_lag_s),
                          idle_from=self.idle_from, idle=(plan.params.idle, self.idle[1]))

    def with_parts(self, right: Pieces | None, nod: Extremes | None, sway: Extremes | None,
                   left: Pieces | None = None, keep_from: float = -math.inf,
                   lift: Extremes | None = None) -> MotionPlan:
        """This plan with parts that rule from their starts on (the reactive
        performer's re-plans, live/motion/reactive.py), the parts over before
        ``keep_from`` dropped."""
        def add(line: Timeline, part: Any) -> Timeline:
            return (line if part is None else line.appended(part)).since(keep_from)
        lifted = self.lift
        if lift is not None:
            lifted = Timeline((lift,)) if lifted is None else add(lifted, lift)
        return MotionPlan(self.rig, self.pivot, self.plans, add(self.right, right),
                          add(self.left, left), add(self.nod, nod), add(self.sway, sway),
                          self.follow, lifted, self.idle_from, self.idle)

    def since(self, t: float) -> MotionPlan:
        """Drop the oldest segment plans whose every part is over or superseded
        by ``t`` (for a long live run); samples at ``t`` and later are unchanged."""
        drop = 0
        for k in range(len(self.plans) - 1):
            nxt = self.plans[k + 1]
            if max(nxt.right.start, nxt.nod.start, nxt.sway.start) <= t \
                    and self.plans[k].left.end <= t:
                drop = k + 1
            else:
                break
        if not drop:
            return self
        out = MotionPlan.empty(self.rig, self.plans[drop].params, self.idle_from)
        for p in self.plans[drop:]:
            out = out.appended(p)
        return out

    def resume_state(self, state: MotionState, now: float) -> MotionState:
        """``state`` moved to ``now`` when the next segment comes late (the
        clock already runs on this plan's provisional tail): the next part then
        starts where the body is now, so there is no jump."""
        rhythm = state.rhythm
        if now <= state.time_s:
            if rhythm.sway_s >= now and rhythm.nod_up_s >= now:
                return state
            # In time for the hand, not for the head and torso: their last
            # extreme has passed and this plan's tail has moved on from it (the
            # torso settling upright), so they set off from where they are now.
            return replace(state, rhythm=self._rhythm_from(rhythm, now))
        if state.hand is None and not self.plans:
            # Nothing planned yet: the part sets off from the ready pose as it
            # would offline, only not before ``now``.
            return replace(state, time_s=now, rhythm=self._rhythm_from(rhythm, now))
        hand = np.array(self.right.sample_one(now))
        return replace(state, time_s=now, hand=hand, leave=Leave.straight(),
                       start=Start.FROM_REST, at_beat=False, rhythm=self._rhythm_from(rhythm, now))

    def _rhythm_from(self, rhythm: RhythmState, now: float) -> RhythmState:
        """The nods and sway resumed at ``now``, from the angle this plan shows then."""
        if rhythm.sway_s < now:
            rhythm = replace(rhythm, sway_s=now, sway_value=self.sway.sample_one(now))
        return replace(rhythm, nod_up_s=max(rhythm.nod_up_s, now))

    def kernel_args(self) -> tuple[Any, ...]:
        """The arrays and scalars ``sampling.plan_rows_into`` reads, in its
        order (gathered once per plan, on first use)."""
        args = self._args
        if args is None:
            lift = self.lift.line if self.lift is not None else _NO_LIFT
            gain, lag = self.follow
            args = (*self.right.line, *self.left.line, *self.nod.line, *self.sway.line,
                    self.lift is not None, *lift, *self.still().arrays, IDLE_CONSTS,
                    float(self.idle[0]), float(self.idle[1]), *self._pivot_xy,
                    float(gain), float(lag))
            object.__setattr__(self, "_args", args)
        return args

    def limb_table(self) -> tuple[np.ndarray, np.ndarray]:
        """What the limb layers read (live/motion/layers.py), gathered once
        per plan on first use: the segments' starts (S,) and one row per
        segment of LIMB_COLUMNS (S, 11); a plan with no segments has one row
        of the defaults starting at +inf (it never rules; its settings apply)."""
        table = self._limbs
        if table is None:
            rows = [_limb_row(p.start_s, p.end_s, p.params, p.level, p.weight_side)
                    for p in self.plans] or [_limb_row(math.inf, math.inf, MotionParams(), 0.5, 1.0)]
            arr = np.array(rows, dtype=float).reshape(len(rows), len(LIMB_COLUMNS))
            table = (np.ascontiguousarray(arr[:, 0]), arr)
            object.__setattr__(self, "_limbs", table)
        return table

    def sample(self, t: float) -> BodyTargets:
        """Body targets at one time (the live path)."""
        rows = self.sample_rows(t)
        return BodyTargets(rows[0], rows[1], rows[2], rows[3], rows[4:6])

    def sample_rows(self, t: float) -> np.ndarray:
        """One frame's targets (6, 3): the right and left wrist targets, the
        torso (0, 0, roll), the head (nod, 0, 0) and the two hands' leads
        (live/body/ik.py solve_pose_rows takes them as they are). The kernel
        ``sample_many`` loops over (sampling.plan_rows_into)."""
        return sampling.plan_rows_many(np.array([t], dtype=float),
                                       *(self._args or self.kernel_args()))[0]

    def sample_many(self, times: np.ndarray) -> BodyTargets:
        """Body targets (..., 3) at many times at once (offline). Each hand
        leads toward where its motion of a lag ago would have carried it:
        2 p(t - lag) - p(t - 2 lag) - p(t), zero at steady speed (relaxed in
        legato), onward just after a sudden stop (the follow-through of an
        ictus), trailing as the hand speeds up."""
        times = np.asarray(times, dtype=float)
        flat = np.ascontiguousarray(times.reshape(-1))
        rows = sampling.plan_rows_many(flat, *(self._args or self.kernel_args()))
        rows = rows.reshape(times.shape + (6, 3))
        return BodyTargets(rows[..., 0, :], rows[..., 1, :], rows[..., 2, :], rows[..., 3, :],
                           rows[..., 4:6, :])

    def world_right(self, times: np.ndarray, idle: np.ndarray | None = None) -> np.ndarray:
        """The planned right wrist (character frame, before the sway turn-back),
        the idle's breath included."""
        times = np.asarray(times, dtype=float)
        right = self.right.sample(times)
        if self.lift is not None:
            right[..., 1] += self.lift.sample(times)
        idle = self.idle_many(times) if idle is None else idle
        right[..., 1] += idle[..., 0]
        right[..., 2] += idle[..., 1]
        return right

    def idle_many(self, times: np.ndarray) -> np.ndarray:
        """The idle's (rise, forward, head, roll) at ``times`` (..., 4)."""
        return idle_many(self.still(), times, *self.idle)

    def keyframes(self) -> list[dict[str, Any]]:
        return [k for p in self.plans for k in p.keyframe_records()]


# the limb table's columns (MotionPlan.limb_table; live/motion/layers.py reads them by index)
LIMB_COLUMNS = ("start_s", "end_s", "hand_grip", "level", "hand_firm", "nod_deg", "weight_side",
                "hip_shift", "knee_dip", "hands", "legs")


def _limb_row(start_s: float, end_s: float, params: MotionParams, level: float,
              side: float) -> list[float]:
    return [start_s, end_s, params.hand_grip, level, params.hand_firm, params.nod_deg, side,
            params.hip_shift, params.knee_dip, float(params.hands), float(params.legs)]


def _joined(line: Timeline, part: Pieces) -> Pieces:
    """``part`` made continuous: each piece sets off from where the hand is
    when it begins (where ``line`` has it, for the first; where the piece
    before has it, for the rest). A segment's left-hand gestures are planned
    from home, but a gesture may still be out when the next begins (a long
    note's extension, a mirrored climax over the segment's end, overlapping
    marks), and a switch must not jump."""
    hx, hy, hz = line.sample_one(part.start)
    ctrl = sampling.joined_controls(part.t0, part.dur, part.ctrl, part.prof, part.arc, hx, hy, hz,
                                    JOIN_TOL)
    if np.array_equal(ctrl, part.ctrl):
        return part
    return Pieces(part.t0, part.dur, ctrl, part.prof, ctrl[0, 0])


def plan_song(segments: Iterable[Segment], rig: Rig,
              params: MotionParams | Callable[[int, Segment], MotionParams],
              state: MotionState | None = None) -> MotionPlan:
    """Plan every segment in order (``params`` may vary per segment)."""
    choose = params if callable(params) else (lambda _k, _s: params)
    state = state or MotionState()
    plan: MotionPlan | None = None
    for k, seg in enumerate(segments):
        p = choose(k, seg)
        if plan is None:
            plan = MotionPlan.empty(rig, p)
        sp, state = plan_segment(seg, state, p, rig, index=k)
        plan = plan.appended(sp)
    if plan is None:
        plan = MotionPlan.empty(rig, params if isinstance(params, MotionParams) else MotionParams())
    return plan
