"""Pieces made from a MIDI file as a user would make them: its velocities
swept over time (a crescendo), a silence cut into every part. The tests on
real melodies (tests/test_performer_shapes.py) and the docs' pictures
(docs/figures.py) play them.

    revoiced("air.mid", "cresc.mid", 30, 120)     # note_on velocities 30 -> 120 by time
    cut_s = silenced("air.mid", "gap.mid", 30.0, 12.0)
    retempoed("air.mid", "air90.mid", 90.0)         # the same music at 90 bpm
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path

import mido
import numpy as np

__all__ = ["retempoed", "revoiced", "silenced", "timed_events", "track_from"]


def timed_events(track: mido.MidiTrack) -> Iterator[tuple[int, mido.Message]]:
    """(absolute tick, message) of each message of a track."""
    t = 0
    for msg in track:
        t += msg.time
        yield t, msg


def track_from(events: Iterable[tuple[int, mido.Message]]) -> mido.MidiTrack:
    """A track of (absolute tick, message) pairs, in time order."""
    out, last = mido.MidiTrack(), 0
    for t, msg in sorted(events, key=lambda e: e[0]):
        out.append(msg.copy(time=t - last))
        last = t
    return out


def revoiced(src: str | Path, dst: str | Path, lo: int, hi: int) -> Path:
    """``src`` with every note_on's velocity going from ``lo`` at the start to
    ``hi`` at the end (by time; ``lo == hi``: one velocity throughout)."""
    mid = mido.MidiFile(src)
    ticks = max(1, max(t for tr in mid.tracks for t, _ in timed_events(tr)))
    out = mido.MidiFile(type=mid.type, ticks_per_beat=mid.ticks_per_beat)
    for tr in mid.tracks:
        out.tracks.append(track_from([(t, m.copy(velocity=round(lo + (hi - lo) * t / ticks))
                                   if m.type == "note_on" and m.velocity else m)
                                  for t, m in timed_events(tr)]))
    out.save(dst)
    return Path(dst)


def silenced(src: str | Path, dst: str | Path, at_s: float, gap_s: float) -> float:
    """``src`` with ``gap_s`` of silence in every part from the first bar line
    (4 beats) after ``at_s``: notes sounding there end at it, everything later
    comes ``gap_s`` later. Returns the cut's time in seconds (at the first tempo)."""
    mid = mido.MidiFile(src)
    tpb = mid.ticks_per_beat
    tempo = next((m.tempo for tr in mid.tracks for m in tr if m.type == "set_tempo"), 500000)
    bar = 4 * tpb
    cut = int(np.ceil(mido.second2tick(at_s, tpb, tempo) / bar) * bar)
    gap = int(round(mido.second2tick(gap_s, tpb, tempo)))
    out = mido.MidiFile(type=mid.type, ticks_per_beat=tpb)
    for tr in mid.tracks:
        events, sounding = [], set()
        for t, m in timed_events(tr):
            on = m.type == "note_on" and m.velocity > 0
            off = m.type == "note_off" or (m.type == "note_on" and m.velocity == 0)
            key = (getattr(m, "channel", None), getattr(m, "note", None))
            if t < cut or (t == cut and off):
                if on:
                    sounding.add(key)
                elif off:
                    sounding.discard(key)
                events.append((t, m))
            elif off and key in sounding:
                sounding.discard(key)            # ended at the cut
            else:
                events.append((t + gap, m))
        events += [(cut, mido.Message("note_off", channel=c, note=n)) for c, n in sorted(sounding)]
        out.tracks.append(track_from(events))
    out.save(dst)
    return float(mido.tick2second(cut, tpb, tempo))


def retempoed(src: str | Path, dst: str | Path, bpm: float) -> Path:
    """``src`` played at ``bpm``: every tempo of its map scaled by one factor,
    the first one becoming ``bpm`` (a file without a tempo is at 120)."""
    mid = mido.MidiFile(src)
    first = next((m.tempo for tr in mid.tracks for m in tr if m.type == "set_tempo"), 500000)
    scale = 60_000_000 / bpm / first
    out = mido.MidiFile(type=mid.type, ticks_per_beat=mid.ticks_per_beat)
    for k, tr in enumerate(mid.tracks):
        events = [(t, m.copy(tempo=round(m.tempo * scale)) if m.type == "set_tempo" else m)
                  for t, m in timed_events(tr)]
        if k == 0 and not any(m.type == "set_tempo" for _, m in events):
            events.insert(0, (0, mido.MetaMessage("set_tempo", tempo=round(first * scale))))
        out.tracks.append(track_from(events))
    out.save(dst)
    return Path(dst)
