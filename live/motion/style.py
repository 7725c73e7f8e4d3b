"""The ``auto`` style: the style follows the music as it plays (docs/MOTION.md "Styles").

Per segment, from its own notes only (what is known when it is planned, so
live and offline agree), a few features of the music are read: the tempo, how
many notes and beats sound per second, how detached the notes are (sounding
time over the time to the next onset), how loud, and whether the off-beats
come late (swing). Two axes come of them:

- *energy* (0..1): slow, sparse, legato and soft toward 0; fast, dense,
  detached and loud toward 1;
- *swing* (0..1): off-beats at the half beat (straight) toward 0, at the
  triplet (long-short) toward 1.

Both are smoothed across segments (a share of the way toward each segment's
own reading, by at most a small step per segment), so no segment jumps in
style. They weigh the anchor presets (``ANCHORS``: classical, country, jazz):
jazz by the swing, and the rest between classical (low energy) and country
(high energy). The style fields are the weighted mean of the anchors' values
(a key an anchor does not set has the motion section's value), so every value
lies within the presets' own and within its field's bounds; the head's swing
is the measured off-beat when the music swings.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from live.config.sections import AUTO_ANCHORS as ANCHORS
from live.midi.notes import Note
from live.motion.expression import BOUNDS, raw_level
from live.motion.params import AutoParams, MotionParams

# Feature -> 0..1 "energy" reading: (value read as 0, value read as 1, weight)
TEMPO_BPM = (70.0, 170.0, 0.35)     # beats per minute (a beat: four sixteenths)
NOTE_RATE = (2.0, 6.0, 0.25)        # pitched onsets per second
BEAT_RATE = (1.0, 3.0, 0.15)        # beats (onsets shared with the rhythm part) per second
DETACHED = (0.95, 0.5, 0.1)         # median sounding time over inter-onset interval (legato 1)
LOUDNESS = (0.0, 1.0, 0.15)         # the segment's loudness level (expression.raw_level)
ENERGY_CLASSICAL, ENERGY_COUNTRY = 0.12, 0.5  # energy at which the style is all classical / all country

# Swing: onsets' phase within the beat, from the beat the segment's onsets mark most
ON_BEAT = 0.1                       # within this share of a beat of the beat: on it
STRAIGHT_PLACES = (0.25, 0.5, 0.75)  # off-beats of a straight beat (eighths, sixteenths) ...
SWUNG_PLACES = (1.0 / 3.0, 2.0 / 3.0)  # ... and of a swung one (the triplet's long-short)
MIN_OFF_BEATS, MIN_OFF_SHARE = 3, 0.15  # fewer off-beats than this (or share of onsets): no reading
SWUNG_SHARE = (0.3, 0.7)            # the swung places' share of off-beats read as swing 0 and 1
HEAD_SWING = (0.6, 0.72)            # the head's swing is the off-beat phase, within these
HEAD_SWING_OFF = 0.8                # ... eased from this (where it is all but straight) by the swing
SWING_ON = 0.2                      # below this swing the head rises straight (swing 0; at 0.2
                                    # its swing would be 0.77: all but the same rise)

FOLLOW = 0.4                        # share of the way toward a segment's reading ...
ENERGY_STEP = 0.05                  # ... but at most this far per segment: the energy (its
                                    # classical-to-country span is 0.38, steepest 1.5x that) ...
SWING_STEP = 0.15                   # ... and the swing (the jazz share itself)
NONE = -1.0                         # no segment before: the first one is read as it is


@dataclass(frozen=True, slots=True)
class Reading:
    """What one segment's notes say, each 0..1 (None: no reading)."""

    energy: float | None
    swing: float | None
    off_beat: float | None          # the median off-beat phase (0.5 straight, 0.67 triplet)


@dataclass(frozen=True, slots=True)
class StyleState:
    """The smoothed axes the last segment left (NONE: no segment yet)."""

    energy: float = NONE
    swing: float = NONE
    off_beat: float = 0.5


@dataclass(frozen=True, slots=True)
class Style:
    """What auto chose for one segment."""

    energy: float
    swing: float
    off_beat: float
    weights: tuple[float, float, float]   # of ANCHORS
    values: tuple[tuple[str, float], ...]  # the style fields laid over the params

    def as_json(self) -> dict[str, Any]:
        return {"energy": round(self.energy, 4), "swing": round(self.swing, 4),
                "off_beat": round(self.off_beat, 4),
                "weights": {k: round(w, 4) for k, w in zip(ANCHORS, self.weights, strict=True)},
                "values": {k: round(v, 6) for k, v in self.values}}


def _unit(value: float, scale: tuple[float, float, float]) -> float:
    lo, hi, _ = scale
    return float(np.clip((value - lo) / (hi - lo), 0.0, 1.0))


def swing_reading(notes: tuple[Note, ...]) -> tuple[float | None, float | None]:
    """(swing 0..1, median swung off-beat phase) of the pitched onsets, (None,
    None) with too few off-beats to tell.

    Phases are taken in the segment's beat (four sixteenths at its median
    tempo) from the phase most onsets share (the beat), so no bar line or
    absolute time is needed. Each off-beat onset goes to the nearest place of
    a straight beat (its quarters) or of a swung one (its thirds): the swing is
    the thirds' share, so straight sixteenths and dotted rhythms read straight,
    triplet long-shorts swung."""
    pitched = [n for n in notes if not n.is_rest]
    if len(pitched) < MIN_OFF_BEATS + 1:
        return None, None
    beat = 4.0 * float(np.median([n.sixteenth_s for n in pitched]))
    phase = np.array([n.onset_s / beat for n in pitched]) % 1.0
    gap = (phase[:, None] - phase[None, :] + 0.5) % 1.0 - 0.5
    votes = (np.abs(gap) < ON_BEAT).sum(axis=1)
    best = int(np.argmax(votes))
    near = np.abs(gap[:, best]) < ON_BEAT
    anchor = phase[best] + float(np.mean(gap[near, best]))   # the beat: the mean of its onsets
    rel = (phase - anchor) % 1.0
    off = rel[(rel > ON_BEAT) & (rel < 1.0 - ON_BEAT)]
    if len(off) < MIN_OFF_BEATS or len(off) < MIN_OFF_SHARE * len(pitched):
        return None, None
    places = np.array(STRAIGHT_PLACES + SWUNG_PLACES)
    nearest = np.argmin(np.abs(off[:, None] - places[None, :]), axis=1)
    swung = nearest >= len(STRAIGHT_PLACES)
    share = float(swung.mean())
    late = off[swung & (off > 0.5)]
    return (smoothstep(share, *SWUNG_SHARE),
            float(np.median(late)) if len(late) else None)


def reading(notes: tuple[Note, ...], start_s: float, end_s: float) -> Reading:
    """The segment's own energy and swing (each None if its notes say nothing)."""
    pitched = [n for n in notes if not n.is_rest]
    if not pitched:
        return Reading(None, None, None)
    length = max(end_s - start_s, 1e-3)
    bpm = 60.0 / (4.0 * float(np.median([n.sixteenth_s for n in pitched])))
    onsets = np.array([n.onset_s for n in pitched])
    ioi = np.diff(np.append(onsets, end_s))
    sounding = np.array([n.duration_s for n in pitched])
    ok = ioi > 1e-3
    legato = float(np.median(np.clip(sounding[ok] / ioi[ok], 0.0, 1.0))) if ok.any() else 1.0
    beats = sum(1 for n in notes if n.is_beat)
    parts = ((bpm, TEMPO_BPM), (len(pitched) / length, NOTE_RATE), (beats / length, BEAT_RATE),
             (legato, DETACHED), (raw_level(notes) or 0.0, LOUDNESS))
    energy = sum(scale[2] * _unit(v, scale) for v, scale in parts) / sum(s[2] for _, s in parts)
    swing, off_beat = swing_reading(notes)
    return Reading(float(energy), swing, off_beat)


def _toward(before: float, raw: float | None, step: float) -> float:
    if raw is None:
        return before
    if before == NONE:
        return raw
    return before + float(np.clip(FOLLOW * (raw - before), -step, step))


def followed(state: StyleState, read: Reading) -> StyleState:
    """The axes moved toward ``read`` from where the last segment left them.
    What a segment does not read stays; a first segment is read as it is
    (what it cannot read starts in the middle: energy 0.5, straight)."""
    energy = _toward(state.energy, read.energy, ENERGY_STEP)
    swing = _toward(state.swing, read.swing, SWING_STEP)
    off_beat = _toward(NONE if state.swing == NONE else state.off_beat, read.off_beat, 1.0)
    return StyleState(0.5 if energy == NONE else energy, 0.0 if swing == NONE else swing,
                      0.5 if off_beat == NONE else off_beat)


def smoothstep(x: float, lo: float, hi: float) -> float:
    u = min(1.0, max(0.0, (x - lo) / (hi - lo)))
    return u * u * (3.0 - 2.0 * u)


def weights(state: StyleState) -> tuple[float, float, float]:
    """Classical, country and jazz shares (summing to 1) of the smoothed axes."""
    jazz = state.swing
    country = (1.0 - jazz) * smoothstep(state.energy, ENERGY_CLASSICAL, ENERGY_COUNTRY)
    return 1.0 - jazz - country, country, jazz


def blend(params: AutoParams, state: StyleState) -> Style:
    """The style for ``state``: each anchor key's weighted mean over the
    anchors (``params``' own value where an anchor leaves the key), within its
    bounds; the head's swing follows the measured off-beat when the music swings.
    Keys set live (``params.pinned``) keep their value."""
    w = weights(state)
    anchors = [params.anchor(name) for name in ANCHORS]
    values = {}
    for key in sorted({k for a in anchors for k in a} - {"swing"} - set(params.pinned)):
        mean = sum(wk * float(a.get(key, getattr(params, key)))
                   for a, wk in zip(anchors, w, strict=True))
        lo, hi = BOUNDS[key]
        values[key] = float(min(hi, max(lo, mean)))
    head = 0.0
    if state.swing >= SWING_ON:
        off = float(np.clip(state.off_beat, *HEAD_SWING))
        head = HEAD_SWING_OFF + state.swing * (off - HEAD_SWING_OFF)
    if "swing" not in params.pinned:
        values["swing"] = head
    return Style(state.energy, state.swing, state.off_beat, w, tuple(sorted(values.items())))


def styled(params: MotionParams, state: StyleState, notes: tuple[Note, ...], start_s: float,
           end_s: float) -> tuple[MotionParams, StyleState, Style | None]:
    """The params a segment is planned with, the style state it leaves and
    what auto chose (None, and ``params`` as given, unless the preset is auto)."""
    if not isinstance(params, AutoParams):
        return params, state, None
    state = followed(state, reading(notes, start_s, end_s))
    style = blend(params, state)
    values: dict[str, Any] = dict(style.values)
    return replace(params, **values), state, style
