"""Grace notes and fast runs folded into their main note (pure functions).

A conductor does not beat a grace note: the hand goes to the main note and
the ornament rides on that gesture. A note is *folded* when the next note of
its segment comes less than ``grace_s`` after its onset and it is neither a
beat, a rest, nor the segment's first note (that keyframe is the turn); the
main note is the first following note that is not folded itself, and it must
be pitched (a run leads into it). A folded keyframe keeps its time (x by time
across the sweep, beats never move) and has its height pulled toward its
main note's, as far as the segment's pitch order allows: every pair of
pitched notes of different pitch keeps the order of its heights.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from live.midi.notes import Note

# How much of its own interval to the main note a folded height keeps, tried
# in turn: the first that breaks no pitch order wins (1.0: not folded).
KEEP_STEPS = (0.25, 0.5, 0.75, 1.0)


def folded(notes: Sequence[Note], grace_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(fold, main): which notes are folded (bool, per note) and each folded
    note's main note index (-1 for notes not folded)."""
    count = len(notes)
    fold = np.zeros(count, dtype=bool)
    main = np.full(count, -1, dtype=int)
    if grace_s <= 0.0 or count < 3:
        return fold, main
    for k in range(count - 2, 0, -1):      # from the end: a run resolves to the note after it
        note, after = notes[k], notes[k + 1]
        if (not note.is_beat and note.pitch is not None and after.pitch is not None
                and after.onset_s - note.onset_s < grace_s):
            fold[k] = True
            main[k] = main[k + 1] if fold[k + 1] else k + 1
    return fold, main


def fold_heights(heights: np.ndarray, notes: Sequence[Note], grace_s: float) -> np.ndarray:
    """Keyframe heights with folded notes pulled toward their main note's
    (``KEEP_STEPS``), pitch order kept (see the module docstring)."""
    fold, main = folded(notes, grace_s)
    if not fold.any():
        return heights
    raw = np.asarray(heights, dtype=float)
    pitched = np.array([n.pitch is not None for n in notes])
    pitch = np.array([n.pitch if n.pitch is not None else 0 for n in notes], dtype=float)
    # pairs whose order is asked: both pitched, different pitches
    asked = pitched[:, None] & pitched[None, :] & (pitch[:, None] != pitch[None, :])
    want = np.sign(pitch[:, None] - pitch[None, :])
    step = np.where(fold, 0, len(KEEP_STEPS) - 1)
    idx = np.flatnonzero(fold)
    for _ in range(len(KEEP_STEPS)):
        keep = np.asarray(KEEP_STEPS)[step]
        out = raw.copy()
        out[idx] = raw[main[idx]] + keep[idx] * (raw[idx] - raw[main[idx]])
        broken = asked & (np.sign(out[:, None] - out[None, :]) != want)
        bad = broken.any(axis=1) & (step < len(KEEP_STEPS) - 1)
        if not bad.any():
            return out
        step = step + bad            # those keep more of their own height next time
    return raw
