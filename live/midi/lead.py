"""When the melody rests while the band plays on: the next most
melodic part takes over until the melody returns (docs/MOTION.md "Never frozen").

Offline (``followed_notes``): a file's melody notes are known in advance, so each stretch
where the melody is silent for longer than ``midi.follow_gap_s`` while other
parts sound is filled with the notes of the highest-pitched part that plays
there (the drums last), through the same ``NoteTracker`` the melody went
through, so its beats come from the same rhythm part. Where that part itself
pauses, the next part fills in, and so on.

Live (``LiveLead``, in front of the performer's tracker): the same rule as
far as it is causal. Once the melody has sounded nothing for ``gap_s`` while
another part plays, the highest-pitched part heard since the melody fell
silent (at least ``MIN_NOTES`` onsets, still playing; the drums last) hands
its notes to the tracker as the melody's, until the melody's next note takes
over at once or the part itself pauses for ``gap_s`` (then another may
lead). So a lead starts ``gap_s`` into the silence, where offline it starts
at the silence's first note.
"""
from __future__ import annotations

import statistics
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from live.midi.notes import Note
from live.midi.smf import MidiData

DRUM_CHANNEL = 9            # channel 10 as musicians count
MIN_NOTES = 8               # a part with fewer onsets in a stretch does not lead it
MIN_SIXTEENTHS = 1.0        # a rest shorter than this is not kept (as NoteTracker does)
LEGATO_S = 1.0              # live: a leading part's pause shorter than this makes no rest
RECENT_ONSETS = 64          # live: onsets remembered per part (its pitch rank is their median)
TAKE_OVER_SEMITONES = 5.0   # live: a part this much higher than the leader takes over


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


@dataclass(slots=True)
class LiveLead:
    """The live lead, stateful and clock-free: ``feed(t, msg)`` returns the
    stamped messages the tracker gets for it (the message itself, and a copy
    on the melody channel while its part leads), ``advance(now)`` those that
    time alone releases. ``melody`` is a mido channel; ``gap_s`` 0 turns it off.

    The leading part's note-offs are held back until it pauses for
    ``LEGATO_S``, then handed over at their own times: offline the led notes
    come without their rests (an accompaniment's detached notes would make a
    rest keyframe a few milliseconds after each beat), so live they join up."""

    melody: int
    gap_s: float
    leader: int | None = None                 # mido channel leading now
    windows: list[Followed] = field(default_factory=list)   # leads over
    _started: bool = False
    _melody_sounding: set[int] = field(default_factory=set)
    _silent_since: float = 0.0                # the melody has sounded nothing since
    _onsets: dict[int, deque[tuple[float, int]]] = field(default_factory=dict)
    _rank: dict[int, float] = field(default_factory=dict)     # per part: its median pitch, drums -1
    _run: dict[int, int] = field(default_factory=dict)        # ... onsets since it last paused gap_s
    _lead_from: float = 0.0
    _leader_last: float = 0.0                 # the leader's last onset
    _leader_sounding: set[int] = field(default_factory=set)
    _held: list[tuple[float, Any]] = field(default_factory=list)   # note-offs held back

    def feed(self, t: float, msg: Any) -> list[tuple[float, Any]]:
        out = self.advance(t)
        out.append((t, msg))
        kind = msg.type
        if self.gap_s <= 0.0 or (kind != "note_on" and kind != "note_off"):
            return out
        if not self._started:
            self._started, self._silent_since = True, t
        is_on = kind == "note_on" and msg.velocity > 0
        ch = msg.channel
        if ch == self.melody:
            if is_on:
                if self.leader is not None:
                    self._end(t)            # the melody's first note takes over at once
                self._melody_sounding.add(msg.note)
            else:
                self._melody_sounding.discard(msg.note)
                if not self._melody_sounding:
                    self._silent_since = t
                    self._onsets.clear()    # the parts are heard afresh over this silence
                    self._run.clear()
            return out
        if is_on:
            self._heard(ch, t, msg.note)
            if not self._melody_sounding and t - self._silent_since > self.gap_s:
                self._pick(t, ch)
        if ch == self.leader:
            as_melody = msg.copy(channel=self.melody)
            if is_on:
                self._leader_last = t
                self._leader_sounding.add(msg.note)
                self._held.clear()          # the next note closes the one before: legato
                out.append((t, as_melody))
            else:
                self._leader_sounding.discard(msg.note)
                self._held.append((t, as_melody))
        return out

    def advance(self, now: float) -> list[tuple[float, Any]]:
        """What time alone releases by ``now``: the leader's held note-offs once
        it has paused ``LEGATO_S``, and the lead's end once it has paused ``gap_s``."""
        out: list[tuple[float, Any]] = []
        if self.leader is None:
            return out
        ended = now - self._leader_last > self.gap_s
        if self._held and not self._leader_sounding and (ended or now - self._held[-1][0] >= LEGATO_S):
            out += self._held
            self._held = []
        if ended:
            self._end(self._leader_last + self.gap_s)
        return out

    def due_s(self) -> float:
        """When ``advance`` next releases something by time alone; inf if nothing waits."""
        if self.leader is None:
            return float("inf")
        due = self._leader_last + self.gap_s
        if self._held and not self._leader_sounding:
            due = min(due, self._held[-1][0] + LEGATO_S)
        return due

    def followed(self, now: float) -> tuple[Followed, ...]:
        """Who led when, the lead under way up to ``now``."""
        if self.leader is None:
            return tuple(self.windows)
        return (*self.windows, Followed(self._lead_from, max(self._lead_from, now), self.leader + 1))

    def _heard(self, ch: int, t: float, pitch: int) -> None:
        onsets = self._onsets.setdefault(ch, deque(maxlen=RECENT_ONSETS))
        paused = not onsets or t - onsets[-1][0] > self.gap_s
        self._run[ch] = 1 if paused else self._run.get(ch, 0) + 1
        onsets.append((t, pitch))

    def _pick(self, t: float, ch: int) -> None:
        """The highest-pitched part playing now (``MIN_NOTES`` onsets without a
        pause of ``gap_s``; the drums last) leads; it takes over from a leader
        ``TAKE_OVER_SEMITONES`` under it (offline the highest of the whole
        stretch leads, which live is known only as the parts come in). It
        takes over with its own note: ``ch``'s, just heard."""
        best: tuple[float, int] | None = None
        for part, count in self._run.items():
            if count < MIN_NOTES or self._onsets[part][-1][0] < t - self.gap_s:
                continue
            rank = (self._ranked(part), -part)
            if best is None or rank > best:
                best = rank
        if best is None or -best[1] != ch or ch == self.leader:
            return
        if self.leader is not None:
            led = self.leader
            height = self._ranked(led) if led in self._onsets else self._rank.get(led, -1.0)
            if best[0] < height + TAKE_OVER_SEMITONES:
                return                      # no flip-flop between parts of about one height
            self._end(t)                    # a higher part came in: it leads
        self.leader, self._lead_from, self._leader_last = -best[1], t, t
        self._leader_sounding.clear()
        self._held = []

    def _ranked(self, part: int) -> float:
        """A part's height: the median pitch of its recent onsets (drums -1),
        worked out when a lead is chosen, not at every note (a flood of notes
        on other channels costs the worker little)."""
        rank = -1.0 if part == DRUM_CHANNEL else float(statistics.median(
            p for _, p in self._onsets[part]))
        self._rank[part] = rank
        return rank

    def _end(self, end_s: float) -> None:
        assert self.leader is not None
        if end_s > self._lead_from:     # a part picked as the melody came back led nothing
            self.windows.append(Followed(self._lead_from, end_s, self.leader + 1))
        self.leader = None
        self._held = []
        self._leader_sounding.clear()
