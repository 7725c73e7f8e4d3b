"""A MIDI file as the note model sees it (docs/DESIGN.md §1): channels picked, notes built.

The file's messages are replayed through ``NoteTracker`` in time order, the
same code path a live port feeds, so offline and live notes agree.
"""
from __future__ import annotations

import heapq
import logging
import statistics
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mido
import numpy as np

from live.config.sections import MidiSection
from live.errors import MidiFileError
from live.midi.lead import Followed, followed_notes
from live.midi.notes import CLOCKS_PER_QUARTER, ClockAt, Note, tracker_from_config
from live.midi.smf import MidiData, read_midi

log = logging.getLogger(__name__)

DRUM_CHANNEL = 9          # channel 10 as musicians count
DEMO_NAME = "demo"
DEMO_FILE = Path(__file__).resolve().parent.parent / "data" / "bach_air_bwv1068.mid"
MIN_BUSY_NOTES = 8        # a part with fewer notes is ornament, not a voice
MIN_BUSY_SHARE = 0.02     # ... or with under 2% of the notes
# Beats from the metre cost one MIDI clock message per 1/24 quarter note of the
# file, gaps included; a corrupt delta time or division can ask for billions
# (tests/test_fuzz.py: test_grid_beats_of_an_absurdly_long_file_are_refused_fast).
# 8192 quarters is 68 minutes at 120 bpm, about a quarter of a second of clocks.
MAX_GRID_QUARTERS = 8192
# The clocks fed for the metre: those this near a melody onset (a beat window
# and the chord window are far less; the rest only move the count).
CLOCK_NEAR_S = 0.5


@dataclass(frozen=True, slots=True)
class Song:
    path: str
    notes: tuple[Note, ...]
    melody_channel: int          # 1-16
    rhythm_channel: int          # 1-16 (with rhythm_source "grid": the melody's own)
    rhythm_source: str           # "channel": its note_ons; "grid": the metre's beats
    tempo_bpm: float             # tempo at the start
    duration_s: float
    followed: tuple[Followed, ...] = ()   # where another part led while the melody rested


@dataclass(frozen=True, slots=True)
class ChannelPick:
    melody: int                  # mido channel 0-15
    rhythm: int | None           # None: beats from the metre grid


def resolve_path(name: str | Path) -> Path:
    return DEMO_FILE if str(name) == DEMO_NAME else Path(name)


def channel_profile(data: MidiData) -> dict[int, list[int]]:
    """Pitches of the note_ons of each channel."""
    pitches: dict[int, list[int]] = {}
    for event in data.events:
        msg = event.message
        if msg.type == "note_on" and msg.velocity > 0:
            pitches.setdefault(msg.channel, []).append(msg.note)
    return pitches


def pick_channels(data: MidiData, melody: int | str = "auto",
                  rhythm: int | str = "auto") -> ChannelPick:
    """docs/DESIGN.md §1: melody = the highest-pitched busy non-drum part; rhythm =
    channel 10 if it has notes, else the lowest-pitched busy part. A piece with
    a single part takes its beats from the metre rather than from itself."""
    profile = channel_profile(data)
    if not profile:
        raise MidiFileError(data.path, "no notes in any channel")
    total = sum(len(p) for p in profile.values())
    busy = [ch for ch, p in profile.items()
            if len(p) >= min(MIN_BUSY_NOTES, total) and len(p) >= MIN_BUSY_SHARE * total]
    busy = busy or list(profile)
    median = {ch: statistics.median(profile[ch]) for ch in busy}

    if melody == "auto":
        tuned = [ch for ch in busy if ch != DRUM_CHANNEL] or busy
        melody_ch = max(tuned, key=lambda ch: (median[ch], len(profile[ch])))
    else:
        melody_ch = int(melody) - 1
        if melody_ch not in profile:
            raise MidiFileError(data.path, f"melody channel {melody} has no notes "
                                f"(channels with notes: {_channel_list(profile)})")
    if rhythm == "auto":
        if DRUM_CHANNEL in profile:
            rhythm_ch: int | None = DRUM_CHANNEL
        else:
            others = [ch for ch in busy if ch != melody_ch]
            rhythm_ch = min(others, key=lambda ch: median[ch]) if others else None
    else:
        rhythm_ch = int(rhythm) - 1
        if rhythm_ch not in profile:
            raise MidiFileError(data.path, f"rhythm channel {rhythm} has no notes "
                                f"(channels with notes: {_channel_list(profile)})")
    return ChannelPick(melody_ch, rhythm_ch)


def _channel_list(profile: Mapping[int, list[int]]) -> str:
    return ", ".join(str(ch + 1) for ch in sorted(profile))


def clock_events(data: MidiData, near: Sequence[float] | None = None
                 ) -> Iterator[tuple[float, Any]]:
    """MIDI clock at 24 per quarter note over the file, as a sequencer sends it.
    With ``near`` (times, sorted), only the clocks within ``CLOCK_NEAR_S`` of
    one, each run led by a ``ClockAt`` that sets the clock count: the metre's
    beats matter only at melody notes, and a long file's clocks cost time."""
    if data.ticks_per_beat <= 0:
        return
    step = data.ticks_per_beat / CLOCKS_PER_QUARTER
    clock = mido.Message("clock")
    last_tick = data.events[-1].tick if data.events else 0
    count = int(last_tick // step) + 1
    while count > 0 and (count - 1) * step > last_tick:   # k * step <= last_tick, in floats
        count -= 1
    while count * step <= last_tick:
        count += 1
    keep = _near(data, step, count, near) if near is not None else None
    skipped = False
    for k in range(count):
        if keep is not None and not keep[k]:
            skipped = True
            continue
        t = data.seconds_at(k * step)
        if skipped:
            yield t, ClockAt(k)
            skipped = False
        yield t, clock


def _near(data: MidiData, step: float, count: int, near: Sequence[float]) -> np.ndarray:
    """Which of the file's ``count`` clocks lie within CLOCK_NEAR_S of a time in ``near``."""
    ticks = np.arange(count) * step
    if data.tempo_map:
        starts = np.array([m[0] for m in data.tempo_map], dtype=float)
        i = np.maximum(np.searchsorted(starts, ticks, side="right") - 1, 0)
        seconds = np.array([m[1] for m in data.tempo_map])[i] + \
            (ticks - starts[i]) * np.array([m[2] for m in data.tempo_map])[i]
    else:
        seconds = ticks * data.seconds_at(1.0)
    times = np.asarray(near, dtype=float)
    if not len(times):
        return np.zeros(count, dtype=bool)
    after = np.clip(np.searchsorted(times, seconds), 0, len(times) - 1)
    before = np.clip(after - 1, 0, len(times) - 1)
    gap = np.minimum(np.abs(times[after] - seconds), np.abs(times[before] - seconds))
    near_enough: np.ndarray = gap <= CLOCK_NEAR_S
    return near_enough


def timed_messages(data: MidiData, with_clock: bool,
                   near: Sequence[float] | None = None) -> Iterator[tuple[float, Any]]:
    messages = ((e.time_s, e.message) for e in data.events)
    if not with_clock:
        return messages
    return heapq.merge(messages, clock_events(data, near), key=lambda pair: pair[0])


def metre_moments(data: MidiData, channel: int) -> list[float]:
    """When the metre's clock matters: the onsets of ``channel``, and each time
    signature (its grid starts at the clock it comes with)."""
    return [e.time_s for e in data.events
            if (e.message.type == "note_on" and e.message.channel == channel
                and e.message.velocity > 0) or e.message.type == "time_signature"]


def initial_tempo(data: MidiData, default_bpm: float) -> float:
    for event in data.events:
        if event.tick > 0:
            break
        if event.message.type == "set_tempo":
            return float(mido.tempo2bpm(event.message.tempo))  # mido is untyped
    return default_bpm


def notes_from_midi(data: MidiData, pick: ChannelPick,
                    config: Mapping[str, Any] | None) -> list[Note]:
    """The notes of ``pick.melody``, the file replayed through a tracker with
    MIDI clock made from its tempo map (as the file source plays it live), so
    the metre can give beats."""
    tracker = tracker_from_config(config, pick.melody, pick.rhythm)
    with_clock = pick.rhythm is None or tracker.metre_beats != "never"
    quarters = (data.events[-1].tick / data.ticks_per_beat
                if data.events and data.ticks_per_beat > 0 else 0.0)
    if quarters > MAX_GRID_QUARTERS:
        if pick.rhythm is None:
            raise MidiFileError(data.path, f"{quarters:.0f} quarter notes long: too long to take "
                                f"beats from the metre (limit {MAX_GRID_QUARTERS}); "
                                "name a rhythm channel")
        with_clock = False     # the rhythm part alone gives the beats
        log.warning("%s: %.0f quarter notes long: no beats from the metre (limit %d)",
                    data.path, quarters, MAX_GRID_QUARTERS)
    notes: list[Note] = []
    near = metre_moments(data, pick.melody)
    for t, msg in timed_messages(data, with_clock=with_clock, near=near):
        tracker.feed(t, msg)
        notes.extend(tracker.advance(t))
    notes.extend(tracker.flush(data.duration_s))
    return notes


def load_song(path: str | Path, melody: int | str = "auto", rhythm: int | str = "auto",
              config: Mapping[str, Any] | None = None) -> Song:
    """Read a MIDI file (or the bundled ``demo``) into a Song; without a
    ``config``, the midi section's defaults."""
    midi_cfg = MidiSection.from_config(config)
    if melody == "auto":
        melody = midi_cfg.melody_channel
    if rhythm == "auto":
        rhythm = midi_cfg.rhythm_channel
    file = resolve_path(path)
    data = read_midi(file)
    pick = pick_channels(data, melody, rhythm)
    notes = notes_from_midi(data, pick, config)
    if not notes:
        raise MidiFileError(str(file), f"no melody notes on channel {pick.melody + 1}")
    notes, followed = followed_notes(
        notes, data.duration_s, data, pick.melody, midi_cfg.follow_gap_s,
        lambda ch: notes_from_midi(data, ChannelPick(ch, pick.rhythm), config))
    return Song(
        path=str(path),
        notes=tuple(notes),
        melody_channel=pick.melody + 1,
        rhythm_channel=(pick.rhythm if pick.rhythm is not None else pick.melody) + 1,
        rhythm_source="channel" if pick.rhythm is not None else "grid",
        tempo_bpm=initial_tempo(data, midi_cfg.tempo_bpm),
        duration_s=data.duration_s,
        followed=followed,
    )
