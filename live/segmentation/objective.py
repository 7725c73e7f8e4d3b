"""The segment objective f1-f4 and feasibility (docs/DESIGN.md §2, paper IV.B).

All terms lie in [0, 1]; smaller is better. A segmentation costs the
time-weighted sum of its segments' f: each moment of music is scored by the
segment it falls in, with a floor of half the ideal duration so tiny segments
are not free.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from live.config.sections import SegmentSection
from live.midi.notes import Note

_SECTION = SegmentSection()   # the defaults, stated once in live/config/sections.py


@dataclass(frozen=True, slots=True)
class SegmentParams:
    """The ``segment`` section as the DP uses it: ``rho_ref`` None means
    'derive it from the music' (``auto`` in the config)."""

    weights: tuple[float, float, float, float] = _SECTION.weights
    ideal_pitch_range: float = _SECTION.ideal_pitch_range   # R*, semitones
    ideal_duration: float = _SECTION.ideal_duration         # D*, sixteenths
    min_notes: int = _SECTION.min_notes
    max_notes: int = _SECTION.max_notes
    max_duration: float = _SECTION.max_duration             # sixteenths
    rho_ref: float | None = None      # beats per sixteenth; None: derive from the music

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> SegmentParams:
        seg = SegmentSection.from_config(config)
        return cls(
            weights=(seg.weights[0], seg.weights[1], seg.weights[2], seg.weights[3]),
            ideal_pitch_range=seg.ideal_pitch_range,
            ideal_duration=seg.ideal_duration,
            min_notes=seg.min_notes,
            max_notes=seg.max_notes,
            max_duration=seg.max_duration,
            rho_ref=None if seg.rho_ref == "auto" else float(seg.rho_ref),
        )

    def for_notes(self, notes: Sequence[Note]) -> SegmentParams:
        """These params with ``rho_ref`` fixed from ``notes`` unless already set."""
        if self.rho_ref is not None:
            return self
        return replace(self, rho_ref=beat_density(notes))

    def as_json(self) -> dict[str, Any]:
        return {
            "weights": list(self.weights),
            "ideal_pitch_range": self.ideal_pitch_range,
            "ideal_duration": self.ideal_duration,
            "min_notes": self.min_notes,
            "max_notes": self.max_notes,
            "max_duration": self.max_duration,
            "rho_ref": self.rho_ref,
        }


def beat_density(notes: Iterable[Note]) -> float:
    """Beat notes per sixteenth over ``notes`` (0 for no duration)."""
    beats = 0
    duration = 0.0
    for note in notes:
        beats += note.is_beat
        duration += note.duration
    return beats / duration if duration > 0 else 0.0


def relative_gap(value: float, ideal: float) -> float:
    return min(1.0, abs(value - ideal) / ideal)


def density_term(beats: int, duration: float, rho_ref: float) -> float:
    if rho_ref <= 0:
        return 0.0
    if duration <= 0:
        return 1.0
    return relative_gap(beats / duration, rho_ref)


def feasible(m: int, duration: float, params: SegmentParams) -> bool:
    if m == 1:
        return True  # so every input has a segmentation
    return params.min_notes <= m <= params.max_notes and duration <= params.max_duration


def time_weight(duration: float, params: SegmentParams) -> float:
    ideal = params.ideal_duration
    return max(duration, ideal / 2) / ideal


def terms_of(m: int, duration: float, beats: int, pitch_lo: float, pitch_hi: float,
             pitched: int, ends_on_beat_or_rest: bool,
             params: SegmentParams) -> tuple[float, float, float, float]:
    """f1..f4 from a segment's running features (shared by every DP)."""
    f1 = 0.0 if ends_on_beat_or_rest else 1.0
    pitch_range = pitch_hi - pitch_lo if pitched >= 2 else 0.0
    f2 = relative_gap(pitch_range, params.ideal_pitch_range)
    f3 = density_term(beats, duration, params.rho_ref or 0.0)
    f4 = relative_gap(duration, params.ideal_duration)
    return f1, f2, f3, f4


def weighted(terms: Sequence[float], params: SegmentParams) -> float:
    w = params.weights
    return w[0] * terms[0] + w[1] * terms[1] + w[2] * terms[2] + w[3] * terms[3]


def segment_terms(notes: Sequence[Note], params: SegmentParams) -> tuple[float, float, float, float]:
    """f1..f4 of one segment given its notes (``params.rho_ref`` must be set)."""
    pitches = [n.pitch for n in notes if n.pitch is not None]
    last = notes[-1]
    return terms_of(
        len(notes),
        sum(n.duration for n in notes),
        sum(n.is_beat for n in notes),
        min(pitches, default=0),
        max(pitches, default=0),
        len(pitches),
        last.is_beat or last.is_rest,
        params,
    )


def segment_cost(notes: Sequence[Note], params: SegmentParams) -> float:
    """The segment's share of the total: f(s) * max(D, D*/2) / D*."""
    duration = sum(n.duration for n in notes)
    return weighted(segment_terms(notes, params), params) * time_weight(duration, params)
