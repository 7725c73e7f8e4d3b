"""Reactive planning (docs/DESIGN.md §3.4): the right hand's sweeps played note by
note as the notes begin, for a live player followed a tenth of a second behind.

The segment planner (``planner.plan_segment``) needs a whole segment before its
first note: at a look-ahead shorter than a phrase it would get one note at a
time. Here each note is placed as it arrives, from what is known and what is
expected:

- a sweep is open from its first note; it runs toward its end of the working
  plane over the *expected* segment length (the DP's recent segments, or eight
  notes before it has any), alternating direction from sweep to sweep;
- a note's x is where the running sweep has carried the hand by its onset
  (time drives x, so x never turns back inside a sweep), its height is its
  pitch against the pitch the sweep opened with (one squash per sweep, so
  heights keep pitch order), its kind (beat: a stop) settled by the tracker;
- each arrival re-plans the rest from the body's current position and
  velocity: an approach that meets the keyframe at the note's onset with the
  sweep's speed (zero at a beat, then a hold of at least two frames), then the
  sweep's coast on to its end. Position and velocity stay continuous;
- a sweep turns after a note it may end on (a beat, or one a rest followed),
  once it has run most of its expected length; it is cut when it has run far
  over it or has the segmenter's most notes.

Pure maths on records; ``live/runtime/reactive.py`` feeds it and keeps the clock.
"""
from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field, replace
from itertools import pairwise

import numpy as np

from live.midi.notes import Note
from live.motion import bezier
from live.motion.gestures import RhythmState, amplitude, settle_tail
from live.motion.params import MotionParams
from live.motion.reach import BodyFrame
from live.motion.timeline import Extremes, Pieces, make_pieces

APEX_SHARE = 0.35            # a beat's rebound peaks this far into the beat (quick rise, long fall)
LANDED_SHARE = 0.9           # ... and is down again this far into it, so a beat a little early finds it down
STEADY_BEATS, STEADY_SHARE = 3, 0.1   # a rebound only on a steady beat (its gaps within 10% of the period)
MIN_REBOUND_PERIOD_S = 0.2   # beats closer than this (a fast run's accents, a flood) do not rebound
REBOUND_SPEED = 0.2          # m/s: the rebound rises no faster than this
SMOOTHSTEP_PEAK = 1.5        # an eased rise's peak speed over its mean
BEAT_HORIZON = 4             # beats more than this many periods on are not predicted
MIN_APPROACH_S = 1.0 / 60.0  # a note that arrives late is still met, a frame on
PITCH_MEMORY = 16            # recent pitches a new sweep takes its mid height from
TURN_SHARE = 0.7             # a sweep may turn once it has run this share of its expected length
CUT_SHARE = 1.5              # ... and is cut at this share
TAIL_SHARE = 0.3             # a sweep past its expected end still has this share of it to go
ROOM_SAMPLES = 25            # x samples of a sweep's room
END_ROOM = 0.6               # a sweep ends where the room above or below falls under this share of the centre's
HEIGHT_ROOM = 0.9            # heights use this share of the reach above and below mid height
SHIFT_SHARE = 0.3            # a sweep's heights shift by at most this share of that room
FLOOR_SHARE = 0.3            # the height's share of the approach's speed when the sweep needs it all
LINEAR_SHARE = 0.6           # ... the recent notes' range this share of it, where tanh is near linear
NOTES_PER_SWEEP = 8          # the expectation before the segmenter has committed a segment
MAX_PROFILE_SLOPE = 2.7      # a speed profile's end slope (x the mean speed), below its fold at 3
SPEED_BY_LEVEL = (0.6, 1.3)  # the approach's speed limit at pp and ff, over the neutral level's
PLACE_STEP = 0.01            # a new sweep's heights and centre move at most this far (arm lengths) ...
PLACED = ("plane_depth", "mid_height", "inward")   # ... from the last sweep's: a turn has the look-ahead


@dataclass(frozen=True, slots=True)
class Sweep:
    """The sweep being played."""

    direction: int          # +1: toward +x
    start_s: float          # its first note's onset
    expect_s: float         # its expected length, fixed when it opened
    x_end: float
    pitch_ref: float        # the pitch drawn at mid height
    room: tuple[float, float]  # the least room above and below mid height over the sweep (m)
    gain: float             # height per semitone (m): leaps of the recent notes fit the approach
    y_ref: float            # the height of ``pitch_ref``: mid height, shifted where the turn came short
    notes: int
    may_turn: bool          # its last note is a beat, or a rest followed it


@dataclass(frozen=True, slots=True)
class FollowState:
    sweep: Sweep | None = None
    direction: int = 1                   # of the next sweep
    pitches: tuple[int, ...] = ()
    rhythm: RhythmState = field(default_factory=RhythmState)
    sweeps: int = 0
    last_onset_s: float = -math.inf


@dataclass(frozen=True, slots=True)
class Step:
    """What one note changes: the right hand's pieces from now on, and the
    head's and torso's new extremes (None: unchanged)."""

    right: Pieces
    nod: Extremes | None
    sway: Extremes | None
    keyframe: np.ndarray
    keyframe_s: float
    lift: Extremes | None   # the beat's rebound from here on
    coast_s: float          # when the hand leaves the keyframe: the next note's part starts there
    turned: bool


def expected_length(segment_starts: list[float], onsets: list[float],
                    fallback_s: float) -> float:
    """How long the next sweep is expected to run: the median of the DP's recent
    segments, else ``NOTES_PER_SWEEP`` times the median gap between notes."""
    if len(segment_starts) >= 2:
        return statistics.median(b - a for a, b in pairwise(segment_starts))
    if len(onsets) >= 3:
        return NOTES_PER_SWEEP * statistics.median(b - a for a, b in pairwise(onsets))
    return fallback_s


def beat_grid(beats: list[float], after: float) -> tuple[float, float, bool] | None:
    """The next beat after ``after`` on the grid of the recent ``beats`` (their
    median spacing through the last), the period, and whether the last
    ``STEADY_BEATS`` kept to that grid (within ``STEADY_SHARE`` of a period)."""
    if len(beats) < 3:
        return None
    period = statistics.median(b - a for a, b in pairwise(beats))
    last = beats[-1]
    if period <= 0 or after - last > BEAT_HORIZON * period:
        return None
    offsets = [(b - last) / period for b in beats[-STEADY_BEATS - 1:]]
    steady = all(abs(o - round(o)) <= STEADY_SHARE for o in offsets)
    return last + period * (math.floor((after - last) / period + 1e-6) + 1), period, steady


def rebound(beat_s: float, now: float, lift_now: float, grid: tuple[float, float, bool] | None,
            intensity: int, frame: BodyFrame, params: MotionParams) -> Extremes | None:
    """The right hand's rebound out of the beat at ``beat_s`` (a conductor's
    beat pattern, added to its height): from where it is now down to nothing at
    the beat, up to its apex ``APEX_SHARE`` into the beat the metre expects,
    and down into the next. Its height is ``l2`` (the drop into a beat, arm
    lengths) by the beat's intensity, no more than rising at ``REBOUND_SPEED``."""
    if grid is None or not grid[2] or grid[1] < MIN_REBOUND_PERIOD_S:
        return None
    period = grid[1]
    hold = max(params.beat_hold_s, 2.0 * MIN_APPROACH_S)
    apex_s = beat_s + hold + APEX_SHARE * period
    down_s = beat_s + LANDED_SHARE * period
    height = min(params.l2 * frame.arm * (0.5 + 0.5 * intensity / 120.0),
                 REBOUND_SPEED * (apex_s - beat_s - hold) / SMOOTHSTEP_PEAK)
    times = [beat_s, beat_s + hold, apex_s, down_s]
    values = [0.0, 0.0, height, 0.0]
    if beat_s > now:
        times, values = [now] + times, [lift_now] + values
    return Extremes(np.array(times), np.array(values))


def hermite(p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray,
            duration: float) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """One cubic piece leaving ``p0`` at velocity ``v0`` and meeting ``p1`` at
    ``v1`` after ``duration``: the Bezier's end tangents give the directions,
    the speed profile (time against arc length) the speeds."""
    ctrl = np.stack([p0, p0 + v0 * duration / 3.0, p1 - v1 * duration / 3.0, p1])
    length = float(bezier.arc_table(ctrl[None])[1][0])
    if length < 1e-9:
        return np.stack([p0, p0, p0, p0]), (1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0)
    a = min(MAX_PROFILE_SLOPE, float(np.linalg.norm(v0)) * duration / length)
    b = min(MAX_PROFILE_SLOPE, float(np.linalg.norm(v1)) * duration / length)
    return ctrl, (1.0 / 3.0, a / 3.0, 2.0 / 3.0, 1.0 - b / 3.0)


def _room(frame: BodyFrame, x: float, y: float) -> tuple[float, float]:
    """How far above and below ``y`` the hand may go at ``x`` on the working
    surface: ``HEIGHT_ROOM`` of the reach sphere's."""
    z = float(frame.depth_at(x))
    s = frame.shoulder
    r = math.sqrt(max(0.0, (0.97 * frame.radius) ** 2 - (x - s[0]) ** 2 - (z - s[2]) ** 2))
    return (max(0.005, HEIGHT_ROOM * (s[1] + r - y)), max(0.005, HEIGHT_ROOM * (y - s[1] + r)))


def _room_over(frame: BodyFrame, x0: float, x1: float, y: float) -> tuple[float, float]:
    rooms = [_room(frame, float(x), y) for x in np.linspace(x0, x1, ROOM_SAMPLES)]
    return min(r[0] for r in rooms), min(r[1] for r in rooms)


def sweep_end(frame: BodyFrame, direction: int) -> float:
    """Where a sweep toward ``direction`` ends: the segment planner's end, or
    nearer the centre where the reach leaves less than ``END_ROOM`` of the
    centre's room above or below mid height (across the chest, with the
    forward curve): heights are not known ahead here, so the sweep keeps
    room for them."""
    centre = _room(frame, frame.x_centre, frame.y_mid)
    end = frame.x_centre
    for x in np.linspace(frame.x_centre, frame.x_centre + direction * frame.x_scale / 2.0,
                         ROOM_SAMPLES):
        up, down = _room(frame, float(x), frame.y_mid)
        if up < END_ROOM * centre[0] or down < END_ROOM * centre[1]:
            break
        end = float(x)
    return end


def _height(sweep: Sweep, pitch: int) -> float:
    """Height by pitch: linear near the sweep's mid pitch, squashed into the
    sweep's room (tanh, each side its own: heights keep their order)."""
    d = (pitch - sweep.pitch_ref) * sweep.gain
    h = sweep.room[0] if d > 0 else sweep.room[1]
    return sweep.y_ref + h * math.tanh(d / h)


def _gain(pitches: tuple[int, ...], ref: float, half_height: float, approach_s: float,
          speed_max: float, sweep_speed: float, frame: BodyFrame, params: MotionParams) -> float:
    """Height per semitone for a new sweep: ``y_scale``, or less where the
    recent notes' largest leap could not be met in the time a note gives
    (``approach_s`` at ``speed_max``), or their range would not fit the reach
    (``LINEAR_SHARE`` of ``half_height``): the whole sweep smaller, its heights
    still in pitch order, rather than one leap cut short."""
    gain = params.y_scale * frame.arm
    spread = max(abs(p - ref) for p in pitches)
    if spread > 0:
        gain = min(gain, LINEAR_SHARE * half_height / spread)
    leaps = [abs(b - a) for a, b in pairwise(pitches)]
    if leaps and max(leaps) > 0:
        gain = min(gain, _height_room(approach_s, speed_max, sweep_speed * approach_s) / max(leaps))
    return gain


def _height_room(duration: float, speed: float, flat: float) -> float:
    """How far the height may change in an approach of ``duration`` at mean
    ``speed`` that also travels ``flat`` across: the sweep's travel takes its
    share first, down to ``FLOOR_SHARE`` of it left for the height."""
    reach = speed * max(duration, MIN_APPROACH_S)
    return max(FLOOR_SHARE * reach, math.sqrt(max(0.0, reach * reach - flat * flat)))


def _point(frame: BodyFrame, x: float, y: float) -> np.ndarray:
    return np.array([x, y, float(frame.depth_at(x))])


def _turns(sweep: Sweep | None, onset_s: float, max_notes: int) -> bool:
    if sweep is None:
        return True
    run = onset_s - sweep.start_s
    if sweep.notes >= max_notes or run >= CUT_SHARE * sweep.expect_s:
        return True
    return sweep.may_turn and run >= TURN_SHARE * sweep.expect_s


def to_ready(now: float, hand: np.ndarray, velocity: np.ndarray, state: FollowState,
             frame: BodyFrame, params: MotionParams) -> tuple[Pieces, FollowState]:
    """The music stopped (All Notes Off: a DAW's stop, a lost input): from
    where the hand is at ``now``, to the ready pose over ``ease_s``; the next
    note opens a new sweep the other way."""
    ctrl, prof = hermite(hand, velocity, frame.neutral_right, np.zeros(3), params.ease_s)
    pieces = make_pieces([now], [now + params.ease_s], ctrl[None], np.array([prof]), hand)
    direction = -state.sweep.direction if state.sweep is not None else state.direction
    return pieces, replace(state, sweep=None, direction=direction)


def level_speed(speed_max: float, level: float, params: MotionParams) -> float:
    """The mean speed allowed into a note at a loudness ``level``: softer
    playing leaps slower (``SPEED_BY_LEVEL`` at pp and ff over the neutral
    level's), never over ``speed_max`` (``live.follow_speed_max``)."""
    lo, hi = SPEED_BY_LEVEL
    gain = (lo + (hi - lo) * level) / (lo + (hi - lo) * params.dynamics_neutral)
    return speed_max * min(1.0, 1.0 + params.dynamics * (gain - 1.0))


def eased_place(before: MotionParams, wanted: MotionParams) -> MotionParams:
    """``wanted`` (a new sweep's params, sized by its level) with where the hand
    works (the plane's depth, the mid height, the centre) moved at most
    ``PLACE_STEP`` from ``before``'s: offline a segment's level moves them
    over a lead-in, here a turn has only the look-ahead, so a change of level
    moves the plane over a few sweeps."""
    moved = {name: min(getattr(before, name) + PLACE_STEP,
                       max(getattr(before, name) - PLACE_STEP, getattr(wanted, name)))
             for name in PLACED}
    return replace(wanted, **moved)


def rest(state: FollowState) -> FollowState:
    """A rest followed the last note: the sweep may turn after it."""
    if state.sweep is None:
        return state
    return replace(state, sweep=replace(state.sweep, may_turn=True))


def key_time(note: Note, now: float) -> float:
    """When the hand meets ``note``: at its onset, or a frame on if it came late."""
    return max(note.onset_s, now + MIN_APPROACH_S)


def play_note(note: Note, now: float, hand: np.ndarray, velocity: np.ndarray,
              ahead: np.ndarray, nod_now: float, sway_now: float, state: FollowState, expect_s: float,
              max_notes: int, speed_max: float, frame: BodyFrame,
              params: MotionParams, grid: tuple[float, float, bool] | None = None,
              lift_now: float = 0.0,
              turn: tuple[MotionParams, BodyFrame, float] | None = None
              ) -> tuple[Step, FollowState]:
    """Place ``note`` (pitched, its kind settled), its part starting at render
    time ``now`` (the render clock, or later: where the hand leaves the last
    note's keyframe, if it has not reached it yet), with the hand at ``hand``
    moving at ``velocity``, the running plan carrying it to ``ahead`` by
    ``key_time``, and the head's pitch and torso's roll at ``nod_now``, ``sway_now``; ``grid``: when
    the metre expects the next beat and its period (``beat_grid``), where the
    coast slows to a stop, so a beat announced late needs no sudden brake, and
    over which a beat's rebound runs (from ``lift_now``). ``params`` and
    ``frame`` and ``speed_max`` are the running sweep's; ``turn``: those a new
    sweep opened by this note plays with (its loudness level's sizes)."""
    assert note.pitch is not None
    t_key = key_time(note, now)
    silent = note.onset_s - state.last_onset_s > params.neutral_gap_s
    turned = silent or _turns(state.sweep, note.onset_s, max_notes)
    pitches = (state.pitches + (note.pitch,))[-PITCH_MEMORY:]
    sweep = state.sweep
    if (turned or sweep is None) and turn is not None:
        params, frame, speed_max = turn
    if turned or sweep is None:
        direction = state.direction if sweep is None else -sweep.direction
        x_end = sweep_end(frame, direction)
        ref = float(statistics.median(pitches))
        room = _room_over(frame, float(ahead[0]), x_end, frame.y_mid)
        half = min(room)
        sweep = Sweep(direction, note.onset_s, expect_s, x_end, ref, room,
                      _gain(pitches, ref, half, t_key - now, speed_max,
                            abs(x_end - float(ahead[0])) / expect_s, frame, params), frame.y_mid,
                      0, False)
    x_key = float(ahead[0])
    # on this sweep's surface: its depth there is part of the way the hand goes
    ahead = _point(frame, x_key, float(ahead[1]))
    if (x_key - sweep.x_end) * sweep.direction > 0:       # never past the sweep's end
        x_key = sweep.x_end
    wanted = _height(sweep, note.pitch)
    y_key = _within_speed(ahead, hand, wanted, t_key - now, speed_max)
    if sweep.notes == 0 and y_key != wanted:
        # the turn could not reach the new sweep's height: the whole sweep
        # shifts, so its heights keep their order about its first
        shift = max(-SHIFT_SHARE * min(room), min(SHIFT_SHARE * min(room),
                                                         y_key - wanted))
        sweep = replace(sweep, y_ref=sweep.y_ref + shift)
        y_key = _within_speed(ahead, hand, _height(sweep, note.pitch),
                              t_key - now, speed_max)
    key = _point(frame, x_key, y_key)

    t_end = max(sweep.start_s + sweep.expect_s, t_key + TAIL_SHARE * sweep.expect_s)
    end = _point(frame, sweep.x_end, float(key[1]))
    cruise = (end - key) / max(t_end - t_key, 1e-3)
    ctrls, profs, starts, ends = [], [], [], []

    def add(t0: float, t1: float, p0: np.ndarray, v0: np.ndarray,
            p1: np.ndarray, v1: np.ndarray) -> None:
        ctrl, prof = hermite(p0, v0, p1, v1, t1 - t0)
        ctrls.append(ctrl)
        profs.append(prof)
        starts.append(t0)
        ends.append(t1)

    zero = np.zeros(3)

    def coast(t0: float, v0: np.ndarray, t1: float) -> None:
        """On to the sweep's end, stopping where the metre expects the next beat."""
        if grid is not None and t0 + MIN_APPROACH_S < grid[0] < t1 - MIN_APPROACH_S:
            mid = key + (end - key) * ((grid[0] - t0) / (t1 - t0))
            mid[2] = float(frame.depth_at(mid[0]))
            add(t0, grid[0], key, v0, mid, zero)
            add(grid[0], t1, mid, zero, end, zero)
        else:
            add(t0, t1, key, v0, end, zero)

    if note.is_beat:
        add(now, t_key, hand, velocity, key, zero)
        hold = max(params.beat_hold_s, 2.0 * MIN_APPROACH_S)
        add(t_key, t_key + hold, key, zero, key, zero)
        coast_s = t_key + hold
        coast(coast_s, zero, max(t_end, coast_s + 0.05))
    else:
        coast_s = t_key
        add(now, t_key, hand, velocity, key, cruise)
        coast(t_key, cruise, t_end)
    # if nothing follows, the hand goes back to the ready pose after a silence
    back = max(ends[-1], note.onset_s + params.neutral_gap_s)
    add(back, back + params.ease_s, end, zero, frame.neutral_right, zero)
    right = make_pieces(starts, ends, np.stack(ctrls), np.array(profs), hand)

    nod = sway = None
    rhythm = state.rhythm
    if note.is_beat:
        nod, sway, rhythm = _on_beat(note, now, nod_now, sway_now, rhythm, t_end, params)
    sweep = replace(sweep, notes=sweep.notes + 1, may_turn=note.is_beat)
    new = FollowState(sweep, sweep.direction, pitches, rhythm,
                      state.sweeps + (1 if turned else 0), note.onset_s)
    lift = rebound(t_key, now, lift_now, grid, note.intensity, frame, params) if note.is_beat else None
    return Step(right, nod, sway, key, t_key, lift, coast_s, turned), new


def _on_beat(note: Note, now: float, nod_now: float, sway_now: float, rhythm: RhythmState,
             t_end: float, params: MotionParams
             ) -> tuple[Extremes | None, Extremes | None, RhythmState]:
    """The head's nod and the torso's sway for a beat announced at ``now``:
    from where they are now into the beat's extreme at its onset, the nod back
    up over ``nod_s``, the sway upright after the sweep if nothing follows. A
    beat within ``min_reversal_s`` of the last one is not marked again.
    (``gestures.nods``/``sways`` plan a segment's beats ahead; here each comes
    a moment before its onset.)"""
    t = note.onset_s
    if t <= now or t - rhythm.sway_s < params.min_reversal_s:
        return None, None, rhythm
    rise = max(params.min_reversal_s, params.nod_s)
    nod = Extremes(np.array([now, t, t + rise]),
                   np.array([nod_now, amplitude(params.nod_deg, note.intensity), 0.0]))
    lean = rhythm.sway_sign * amplitude(params.sway_deg, note.intensity)
    sway = settle_tail([now, t], [sway_now, lean], t_end, params.ease_s)
    return nod, sway, replace(rhythm, nod_up_s=t + rise, sway_s=t, sway_value=lean,
                              sway_sign=-rhythm.sway_sign)


def _within_speed(coast: np.ndarray, hand: np.ndarray, wanted: float, duration: float,
                  speed: float) -> float:
    """The keyframe's height pulled toward where the running sweep would carry
    the hand (``coast``), where the approach from ``hand`` would be faster than
    ``speed`` on average: a leap announced late is played smaller, never late.
    The sweep's own travel takes its share of that speed first, down to
    ``FLOOR_SHARE`` of it left for the height."""
    flat = float(np.hypot(coast[0] - hand[0], coast[2] - hand[2]))
    room = _height_room(duration, speed, flat)
    return float(hand[1]) + max(-room, min(room, wanted - float(hand[1])))
