"""Hypothesis strategies shared by the segmentation tests."""
from __future__ import annotations

from hypothesis import strategies as st

from live.midi.notes import Note
from live.segmentation.objective import SegmentParams

DURATIONS = st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0])


@st.composite
def note_lists(draw, min_size: int = 1, max_size: int = 10) -> list[Note]:
    n = draw(st.integers(min_size, max_size))
    notes = []
    t = 0.0
    for _ in range(n):
        rest = draw(st.booleans()) and draw(st.booleans()) and draw(st.booleans())
        duration = draw(DURATIONS)
        pitch = None if rest else draw(st.integers(40, 90))
        beat = (not rest) and draw(st.booleans())
        notes.append(Note(t, pitch, duration, 0 if rest else draw(st.integers(1, 120)),
                          beat, rest, 0.125))
        t += max(duration, 0.5) * 0.125
    return notes


@st.composite
def segment_params(draw) -> SegmentParams:
    max_notes = draw(st.integers(1, 8))
    return SegmentParams(
        weights=tuple(draw(st.sampled_from([0.0, 0.5, 1.0, 2.0])) for _ in range(4)),
        ideal_pitch_range=draw(st.sampled_from([5.0, 12.0])),
        ideal_duration=draw(st.sampled_from([4.0, 16.0])),
        min_notes=draw(st.integers(1, max_notes)),
        max_notes=max_notes,
        max_duration=draw(st.sampled_from([8.0, 16.0, 64.0])),
        rho_ref=draw(st.one_of(st.none(), st.sampled_from([0.0, 0.1, 0.5]))),
    )
