"""The player's own tempo (live/midi/tempo.py), heard by a NoteTracker from
real pieces' onsets in simulated time: steady, and with a 10 % accelerando or
ritardando over 30 s. At every onset from the fourth beat on, the tracker's
tempo is compared with the true one: within 3 % counts as right, a half or
double tempo as an octave error (and an error).

Each case must be right at 90 % of its onsets or more; the figures of every
case are printed (``pytest -s``) and in docs/DESIGN.md §1."""
from __future__ import annotations

import mido
import numpy as np
import pytest

from live.midi.notes import NoteTracker
from live.midi.tempo import TempoState, estimate, heard
from tests.support.tempo_streams import heard_tempo, stream

RIGHT = 0.03
SHARE = 0.90
# (piece, bpm): duple and compound metres, melody only and with a rhythm part, 90-180 bpm
CASES = [("air", 120), ("air", 150), ("reel", 90), ("reel", 120), ("jig", 70), ("jig", 120),
         ("jig", 180), ("dusty", 90), ("dusty", 120), ("hornpipe", 150), ("rag", 180)]
DRIFTS = {"steady": 0.0, "accelerando": 0.1, "ritardando": -0.1}


def _judged(piece: str, bpm: float, drift: float) -> tuple[float, float]:
    ratio = np.array([r for _, r, _ in heard_tempo(stream(piece, bpm, drift))])
    right = float(np.mean(np.abs(ratio - 1.0) < RIGHT))
    octave = float(np.mean((np.abs(ratio - 2.0) < 2 * RIGHT) | (np.abs(ratio - 0.5) < RIGHT / 2)))
    return right, octave


# every case and drift that stays within 70-180 bpm
DRIFTED = [(piece, bpm, drift) for piece, bpm in CASES for drift, rate in DRIFTS.items()
           if not (rate > 0 and bpm > 150) and not (rate < 0 and bpm < 90)]


@pytest.mark.parametrize("piece,bpm,drift", DRIFTED, ids=[f"{p}-{b}-{d}" for p, b, d in DRIFTED])
def test_the_players_tempo_is_heard(piece, bpm, drift):
    right, octave = _judged(piece, bpm, DRIFTS[drift])
    print(f"\n{piece} at {bpm} bpm {drift}: within 3 % at {right:.0%} of onsets, "
          f"octave errors at {octave:.0%}")
    assert right >= SHARE, (right, octave)


@pytest.mark.parametrize("piece", ["air", "dusty", "rag"])
def test_a_slow_tune_in_short_notes_is_heard_at_double_tempo(piece):
    """The known limit (live/midi/tempo.py): at 70 bpm these tunes' sixteenths
    (the Air's, the rag's) or eighths look exactly like notes of twice the
    length at 140, and the prior takes the faster; --tempo 70 is the answer."""
    right, octave = _judged(piece, 70, 0.0)
    assert right < 0.1 and octave > 0.9


def test_no_estimate_from_too_few_onsets_and_chords_are_one_onset():
    state = TempoState()
    for t in (0.0, 0.5, 0.51, 1.0):
        state = heard(state, t)
    assert state.melody == (0.0, 0.5, 1.0)
    assert estimate(state, 1.0) is None


def test_clock_and_a_fixed_tempo_win_over_the_estimate():
    onsets = np.arange(16) * 0.4            # 150 bpm of quarters
    heard_only = NoteTracker(melody=0, rhythm=None, tempo_auto=True)
    clocked = NoteTracker(melody=0, rhythm=None, tempo_auto=True)
    fixed = NoteTracker(melody=0, rhythm=None, tempo_auto=False, tempo_bpm=90.0, fixed_tempo=True)
    for k in range(24 * 16):                 # MIDI clock at 100 bpm
        clocked.feed(k * 0.025, mido.Message("clock"))
    for t in onsets:
        for tracker in (heard_only, clocked, fixed):
            tracker.feed(float(t) + 10.0, mido.Message("note_on", note=60, velocity=80))
    assert heard_only.tempo_bpm == pytest.approx(150.0, rel=0.01)
    assert heard_only.tempo_source == "estimate"
    assert clocked.tempo_bpm == pytest.approx(100.0, rel=0.01) and clocked.tempo_source == "clock"
    assert fixed.tempo_bpm == 90.0 and fixed.tempo_source == "fixed"
