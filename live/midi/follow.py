"""When the melody rests while the band plays on: the next most
melodic part takes over until the melody returns (docs/MOTION.md "Never frozen").

Offline only: a file's melody notes are known in advance, so each stretch
where the melody is silent for longer than ``midi.follow_gap_s`` while other
parts sound is filled with the notes of the highest-pitched part that plays
there (the drums last), through the same ``NoteTracker`` the melody went
through, so its beats come from the same rhythm part. Where that part itself
pauses, the next part fills in, and so on.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from live.midi.notes import Note
from live.midi.smf import MidiData

DRUM_CHANNEL = 9            # channel 10 as musicians count
MIN_NOTES = 8               # a part with fewer onsets in a stretch does not lead it
MIN_SIXTEENTHS = 1.0        # a rest shorter than this is not kept (as NoteTracker does)


@dataclass(frozen=True, slots=True)
class Followed:
    start_s: float
    end_s: float
    channel: int            # 1-16

    def as_json(self) -> dict[str, float | int]:
        return {"start_s": round(self.start_s, 6), "end_s": round(self.end_s, 6),
                "channel": self.channel}


def onsets_and_pitches(data: MidiData) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per mido channel: note_on times and pitches."""
    times: dict[int, list[float]] = {}
    pitches: dict[int, list[int]] = {}
    for event in data.events:
        msg = event.message
        if msg.type == "note_on" and msg.velocity > 0:
            times.setdefault(msg.channel, []).append(event.time_s)
            pitches.setdefault(msg.channel, []).append(msg.note)
    return {ch: (np.array(times[ch]), np.array(pitches[ch])) for ch in times}


def melody_gaps(notes: tuple[Note, ...] | list[Note], end_s: float,
                gap_s: float) -> list[tuple[float, float]]:
    """Stretches longer than ``gap_s`` with no melody note sounding."""
    gaps, sounding_until = [], 0.0
    for n in notes:
        if n.is_rest:
            continue
        if n.onset_s - sounding_until > gap_s:
            gaps.append((sounding_until, n.onset_s))
        sounding_until = max(sounding_until, n.end_s)
    if end_s - sounding_until > gap_s:
        gaps.append((sounding_until, end_s))
    return gaps


def _runs(times: np.ndarray, gap_s: float) -> list[tuple[float, float]]:
    """Runs of onsets with no pause longer than ``gap_s`` (first, last onset)."""
    if not len(times):
        return []
    cut = np.nonzero(np.diff(times) > gap_s)[0]
    firsts = np.concatenate([[0], cut + 1])
    lasts = np.concatenate([cut, [len(times) - 1]])
    return [(float(times[a]), float(times[b])) for a, b in zip(firsts, lasts, strict=True)]


def cover(a: float, b: float, parts: Mapping[int, tuple[np.ndarray, np.ndarray]],
          exclude: frozenset[int], gap_s: float) -> list[Followed]:
    """Who leads the stretch [a, b): the highest-pitched part with enough
    onsets there (drums last), over its runs; its pauses, recursively, the next."""
    if b - a <= gap_s:
        return []
    best: tuple[float, int] | None = None
    for ch, (t, p) in parts.items():
        if ch in exclude:
            continue
        inside = (t >= a) & (t < b)
        if np.count_nonzero(inside) < MIN_NOTES:
            continue
        rank = (-1.0 if ch == DRUM_CHANNEL else float(np.median(p[inside])), -ch)
        if best is None or rank > best:
            best = rank
    if best is None:
        return []
    ch = -best[1]
    t = parts[ch][0]
    runs = _runs(t[(t >= a) & (t < b)], gap_s)
    out: list[Followed] = []
    holes_from = a
    for r0, r1 in runs:
        out += cover(holes_from, r0, parts, exclude | {ch}, gap_s)
        end = min(b, r1 + gap_s)
        out.append(Followed(r0, end, ch + 1))
        holes_from = end
    out += cover(holes_from, b, parts, exclude | {ch}, gap_s)
    return sorted(out, key=lambda f: f.start_s)


def followed_notes(notes: list[Note], end_s: float, data: MidiData, melody: int,
                   gap_s: float, track: Callable[[int], list[Note]]
                   ) -> tuple[list[Note], tuple[Followed, ...]]:
    """The melody's notes with its long silences filled from other parts
    (``track(channel)``: that channel's notes as a melody), and who led where."""
    if gap_s <= 0.0 or not notes:
        return notes, ()
    parts = onsets_and_pitches(data)
    gaps = melody_gaps(notes, end_s, gap_s)
    windows = [f for a, b in gaps for f in cover(a, b, parts, frozenset({melody}), gap_s)]
    if not windows:
        return notes, ()
    tracked: dict[int, list[Note]] = {}
    out = list(notes)
    for w in windows:
        if w.channel not in tracked:
            tracked[w.channel] = track(w.channel - 1)
        out = _cut_rests(out, w.start_s, w.end_s)
        # the leading part's notes without its rests: an accompaniment's short
        # detached notes would make a rest keyframe a few ms after each beat
        out += _clipped([n for n in tracked[w.channel]
                         if w.start_s <= n.onset_s < w.end_s and not n.is_rest], w.end_s)
    out.sort(key=lambda n: n.onset_s)
    return out, tuple(windows)


def _cut_rests(notes: list[Note], a: float, b: float) -> list[Note]:
    """Rests reaching into [a, b) end at ``a`` (or go, when too short)."""
    out = []
    for n in notes:
        if n.is_rest and n.onset_s < b and n.end_s > a:
            if n.onset_s >= a:
                continue
            dur = (a - n.onset_s) / n.sixteenth_s
            if dur < MIN_SIXTEENTHS:
                continue
            n = replace(n, duration=dur)
        out.append(n)
    return out


def _clipped(notes: list[Note], end_s: float) -> list[Note]:
    """Notes ending by ``end_s``: the melody takes over there."""
    out = []
    for n in notes:
        if n.end_s > end_s:
            n = replace(n, duration=max(0.0, (end_s - n.onset_s) / n.sixteenth_s))
        if not (n.is_rest and n.duration < MIN_SIXTEENTHS):
            out.append(n)
    return out
