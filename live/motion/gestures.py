"""The other body parts (paper V.G, docs/DESIGN.md §4.5, §4.6): the left hand's long-note
extensions and staccato drops, head nods and torso sways on beats.

The left hand lives at its ready pose and every gesture returns there before
the next onset, so a segment's gestures need nothing from the one before.
Nods and sways do carry state across segments (the last extreme), so the
minimum time between two direction changes holds across boundaries too.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from live.midi.notes import Note
from live.motion.durations import longer, shorter
from live.motion.expression import Phrases
from live.motion.params import MotionParams
from live.motion.reach import BodyFrame, left_dropped, left_extended
from live.motion.speed_profiles import End, Start, profile
from live.motion.timeline import Extremes, Pieces, make_pieces

MERGE_GAP_S = 0.05          # long notes closer than this form one extension
STACCATO_DROP_S = (0.04, 0.15)   # the drop lasts the note's sounding time, within these
STACCATO_RETURN_S = 0.35    # the longest return to the ready pose after a drop
NOD_RISE_MAX_S = 3.0        # the slowest rise from a nod, between sparse beats
FAR_PAST = -1e9             # the time of "no extreme yet" (finite: extremes interpolate)
TIME_EPS = 1e-6            # s: spacings compared with this slack, so a clock origin that rounds
                            # differently (live times run from the daemon's start) decides alike


def inter_onset(notes: tuple[Note, ...]) -> list[float | None]:
    """Each pitched note's inter-onset interval inside the segment: to the
    next pitched onset, or to the segment's end if only rests follow; None for
    the last note when nothing follows it in the segment."""
    out: list[float | None] = []
    end = notes[-1].end_s if notes else 0.0
    for k, note in enumerate(notes):
        later = [n for n in notes[k + 1:] if not n.is_rest]
        if later:
            out.append(later[0].onset_s - note.onset_s)
        elif k + 1 < len(notes):
            out.append(end - note.onset_s)
        else:
            out.append(None)
    return out


def is_staccato(note: Note, ioi: float | None, params: MotionParams) -> bool:
    # Compared in sixteenths on the tick grid: an eighth under a quarter's
    # interval at ratio 0.5 is exactly half, not staccato, whatever the float noise.
    return (not note.is_rest and ioi is not None and not longer(note.duration, params.long_note)
            and shorter(note.duration, params.staccato_ratio * ioi / note.sixteenth_s))


def staccato_timing(note: Note, ioi: float | None,
                    params: MotionParams) -> tuple[float, float, float] | None:
    """(drop end, return start, return end) of a staccato gesture, or None if
    the note is not staccato or the next onset leaves no time to come back."""
    if ioi is None or not is_staccato(note, ioi, params):
        return None
    lo, hi = STACCATO_DROP_S
    down_end = note.onset_s + min(hi, max(lo, note.duration_s))
    back_end = min(note.onset_s + ioi - 0.01, down_end + STACCATO_RETURN_S)
    if back_end - down_end < 0.05:
        return None
    return down_end, down_end + min(0.05, 0.25 * (back_end - down_end)), back_end


def long_runs(notes: tuple[Note, ...], params: MotionParams) -> list[tuple[float, float, int]]:
    """(start, end, intensity) of each run of consecutive long notes."""
    runs: list[tuple[float, float, int]] = []
    for note in notes:
        if note.is_rest or not longer(note.duration, params.long_note):
            continue
        if runs and note.onset_s - runs[-1][1] <= MERGE_GAP_S:
            runs[-1] = (runs[-1][0], note.end_s, runs[-1][2])
        else:
            runs.append((note.onset_s, note.end_s, note.intensity))
    return runs


def _straight(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([a, a + (b - a) / 3.0, b - (b - a) / 3.0, b])


def left_hand(notes: tuple[Note, ...], frame: BodyFrame, params: MotionParams) -> Pieces:
    """The left wrist's pieces for one segment (all start and end at home)."""
    home = frame.home_left
    moves: list[tuple[float, float, np.ndarray, np.ndarray, tuple[float, ...]]] = []
    calm = profile(Start.FROM_REST, End.SETTLE)
    for start, end, intensity in long_runs(notes, params):
        ext = left_extended(frame, params, 0.6 + 0.4 * intensity / 120.0)
        ease = min(params.left_ease_s, 0.4 * (end - start))
        moves.append((start, start + ease, home, ext, calm))
        moves.append((end - ease, end, ext, home, calm))
    drop = left_dropped(frame, params)
    snap = profile(Start.FROM_REST, End.STOP, params.stop_fraction)
    for note, ioi in zip(notes, inter_onset(notes), strict=True):
        timing = staccato_timing(note, ioi, params)
        if timing is None:
            continue
        down_end, back_start, back_end = timing
        moves.append((note.onset_s, down_end, home, drop, snap))
        moves.append((back_start, back_end, drop, home, calm))
    moves.sort(key=lambda m: m[0])
    if not moves:
        return make_pieces([], [], np.zeros((0, 4, 3)), np.zeros((0, 4)), home)
    return make_pieces([m[0] for m in moves], [m[1] for m in moves],
                       np.stack([_straight(m[2], m[3]) for m in moves]),
                       np.array([m[4] for m in moves]), home)


@dataclass(frozen=True, slots=True)
class RhythmState:
    """The head's and torso's last extremes, carried from segment to segment."""

    nod_up_s: float = FAR_PAST   # when the head last came back up from a nod
    sway_s: float = FAR_PAST     # time and angle (radians) of the last sway extreme
    sway_value: float = 0.0
    sway_sign: int = 1           # side of the next sway
    level: float = -1.0          # the loudness level the last segment left (expression.NO_LEVEL: none)
    mean_level: float = -1.0     # ... and its slow running mean
    phrases: Phrases = Phrases()  # the phrases' running length and range (expression.py)


def amplitude(deg: float, intensity: float) -> float:
    """A nod's or sway's angle (radians) for ``deg`` at full force, by the beat's intensity."""
    return math.radians(deg) * (0.5 + 0.5 * intensity / 120.0)


def nods(beats: list[tuple[float, int]], state: RhythmState, params: MotionParams,
         until: float = math.inf) -> tuple[list[float], list[float], RhythmState]:
    """Head pitch extremes: down on each accepted beat. The head falls into a
    nod over ``nod_s`` (less if the last rise ended later) and rises over
    ``nod_s``; both last at least ``min_reversal_s``, so no two reversals are
    closer than that. A beat too soon after the last rise is skipped.
    Between sparse beats (the last one: until ``until``, the segment's end,
    where the next segment's first beat usually falls) the rise is slower."""
    h = max(params.min_reversal_s, params.nod_s)
    up = state.nod_up_s
    times, values = [up], [0.0]
    onsets = [b[0] for b in beats]
    for k, (t, intensity) in enumerate(beats):
        # the next beat the head can nod on (closer ones are skipped anyway)
        nxt = next((b for b in onsets[k + 1:] if b >= t + h + params.min_reversal_s - TIME_EPS), until)
        if t - up < params.min_reversal_s - TIME_EPS:
            continue
        fall = max(up, t - h)
        if fall > up:
            times.append(fall)
            values.append(0.0)
        # between sparse beats the head comes up slowly until it falls into
        # the next one, so it keeps moving with the music (never a statue)
        # (with swing: back up at the swung off-beat, a long-short in the head)
        rise = h if nxt == math.inf else max(h, min(nxt - t - h, NOD_RISE_MAX_S))
        if params.swing > 0.0 and nxt != math.inf:
            rise = max(h, min(rise, params.swing * (nxt - t)))
        times += [t, t + rise]
        values += [amplitude(params.nod_deg, intensity), 0.0]
        up = t + rise
    return times, values, replace(state, nod_up_s=up)


def sways(beats: list[tuple[float, int]], state: RhythmState, free_s: float,
          params: MotionParams) -> tuple[list[float], list[float], RhythmState]:
    """Torso roll extremes: to alternate sides on beats at least
    ``min_reversal_s`` apart; after a silence longer than ``neutral_gap_s``
    (counted from ``free_s``, the previous segment's end) it returns upright first."""
    t_last, v_last, sign = state.sway_s, state.sway_value, state.sway_sign
    times, values = [t_last], [v_last]
    ease = params.ease_s
    for t, intensity in beats:
        if t - t_last < params.min_reversal_s - TIME_EPS:
            continue
        settle = max(t_last, free_s)
        if v_last != 0.0 and t - settle > max(params.neutral_gap_s, 2.0 * ease):
            times += [settle, settle + ease]       # the same return as settle_tail's
            values += [v_last, 0.0]
            t_last, v_last = settle + ease, 0.0
        if v_last == 0.0 and t - ease > t_last:
            times.append(t - ease)                 # upright until it sets off
            values.append(0.0)
        t_last, v_last = t, sign * amplitude(params.sway_deg, intensity)
        times.append(t)
        values.append(v_last)
        sign = -sign
    return times, values, replace(state, sway_s=t_last, sway_value=v_last, sway_sign=sign)


def settle_tail(times: list[float], values: list[float], end_s: float,
                ease_s: float) -> Extremes:
    """The extremes with a provisional return to zero after ``end_s`` (the
    segment's end): what happens if no segment follows."""
    t, v = list(times), list(values)
    if v[-1] != 0.0:
        hold = max(t[-1], end_s)
        if hold > t[-1]:
            t.append(hold)
            v.append(v[-1])
        t.append(hold + ease_s)
        v.append(0.0)
    return Extremes(np.array(t), np.array(v))
