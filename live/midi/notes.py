"""The note model (docs/DESIGN.md §1): timestamped MIDI messages in, final Note records out.

One code path for files and live input: a file is replayed into
``NoteTracker.feed`` in time order exactly as a port would deliver it, and
``advance(now)`` hands over the notes that can no longer change.

A melody note becomes final once it has ended (its note_off, the next melody
onset, or ``max_note_s`` for a stuck note) and the beat window after its onset
has passed, so its skyline pitch and ``is_beat`` are settled.

Beats come from the rhythm part (a rhythm onset within the beat window) and,
where that part is silent or never meets the melody, from the metre: the grid
of MIDI clock (a file's tempo map and time signatures turned into clock, or a
sequencer's clock and song position live), ``midi.metre_beats``. Every rule
looks only at what has arrived by the note's beat window, so a file and the
same music played live get the same beats.
"""
from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from live.config.sections import MidiSection
from live.midi.tempo import TempoEstimate, TempoState, estimate, heard

MAX_DURATION = 64.0     # sixteenths (paper IV.A)
MAX_INTENSITY = 120     # paper IV.A
CLOCKS_PER_QUARTER = 24  # MIDI clock
NOTES_OFF_CONTROLS = (120, 123)  # All Sound Off, All Notes Off: the sounding note ends
SPP_CLOCKS = 6           # one song-position unit (a MIDI beat, a sixteenth) in clocks
_MAX_RHYTHM_ONSETS = 4096  # bound on remembered rhythm onsets under a flood
_MIDI = MidiSection()      # the midi section's defaults
# The midi keys a running tracker takes over at once (a live change or a reload).
TRACKER_KEYS = ("chord_window_s", "beat_window_s", "max_note_s", "metre_beats")
# metre_beats "auto": the metre gives a beat where the rhythm part has been
# silent for SILENT_BEATS metre beats, or met fewer than RARELY_SHARE of the last
# COINCIDE_NOTES melody notes (judged once COINCIDE_MIN_NOTES are in).
# It also gives them where the rhythm part plays only off the metre's beats: it
# met fewer than RARELY_SHARE of the last COINCIDE_NOTES melody notes on a
# metre beat while it was playing (judged once GRID_MIN_NOTES are in; notes in
# its silences are not counted, so a drumless intro says nothing about the
# drums), however often it meets the notes between (a bass on the "and"); the
# metre then leads, and those notes between are no beats. Unless the melody
# itself stresses where the rhythm part plays: its notes there last longer (to
# the next onset, on average over the last COINCIDE_NOTES of each) than its
# notes on the metre's beats. Then the file's bar lines are off, not the part:
# abc2midi writes a tune's pickup at tick 0, so a jig with a one-eighth pickup
# has its bass (on the true beats) an eighth after every metre beat.
SILENT_BEATS = 2.0
COINCIDE_NOTES = 16
COINCIDE_MIN_NOTES = 8
GRID_MIN_NOTES = 4
RARELY_SHARE = 0.15
TEMPO_HISTORY = 4096   # tempo estimates kept for the stats
TEMPO_CHANGE = 0.005   # an estimate this much off the last recorded one is recorded
SAME_CLOCK_S = 0.001   # a time signature this soon after a clock takes effect at that clock
RHYTHM, METRE = "rhythm", "metre"    # where a beat came from (Note.beat_from)


@dataclass(frozen=True, slots=True)
class Note:
    """One melody note or rest. ``duration`` is in sixteenths at the tempo in
    force at the onset, clipped to [0, 64]; ``intensity`` is the velocity
    clipped to [0, 120]; ``pitch`` is the MIDI number, None for a rest."""

    onset_s: float
    pitch: int | None
    duration: float
    intensity: int
    is_beat: bool
    is_rest: bool
    sixteenth_s: float = 0.125  # seconds per sixteenth at the onset
    beat_from: str = ""         # a beat's source: RHYTHM (a rhythm part's onset) or METRE (the clock's grid)

    @property
    def duration_s(self) -> float:
        return self.duration * self.sixteenth_s

    @property
    def end_s(self) -> float:
        return self.onset_s + self.duration_s

    def as_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "onset_s": round(self.onset_s, 6),
            "pitch": self.pitch,
            "duration": round(self.duration, 6),
            "intensity": self.intensity,
            "is_beat": self.is_beat,
            "is_rest": self.is_rest,
        }
        if self.beat_from:
            doc["beat_from"] = self.beat_from
        return doc


def sixteenth_seconds(bpm: float) -> float:
    return 60.0 / bpm / 4.0


@dataclass(frozen=True, slots=True)
class ClockAt:
    """Not a MIDI message: the clock count jumps to ``count`` (a file replayed
    offline leaves out the clocks no melody note is near, live/midi/song.py)."""

    count: int
    type: str = "clock_at"


@dataclass(slots=True)
class _Sounding:
    onset_s: float
    pitch: int
    velocity: int
    sixteenth_s: float


@dataclass(slots=True)
class TrackerStats:
    messages: int = 0
    notes: int = 0
    rests: int = 0
    stuck_closed: int = 0
    chord_merged: int = 0
    ignored: int = 0
    metre_beats: int = 0        # beats the metre gave (the rhythm part gave the others)


@dataclass(slots=True)
class NoteTracker:
    """Stateful, clock-free: every call carries the time ``t`` of its message.

    ``melody`` and ``rhythm`` are mido channels (0-15). ``rhythm=None`` takes
    beats from MIDI clock instead (a beat every quarter, or every dotted
    quarter in compound metre): that is how a file with a single part gets beats.
    With a rhythm channel, ``metre_beats`` says when that clock grid gives
    beats too: ``never``; ``always`` (every melody note on it); ``auto`` (where
    the rhythm part is silent or rarely meets the melody). Messages must come
    in non-decreasing time.
    """

    melody: int
    rhythm: int | None
    tempo_bpm: float = _MIDI.tempo_bpm
    chord_window_s: float = _MIDI.chord_window_s
    beat_window_s: float = _MIDI.beat_window_s
    max_note_s: float = _MIDI.max_note_s
    metre_beats: str = _MIDI.metre_beats
    fixed_tempo: bool = False
    tempo_auto: bool = False     # no clock, meta or fixed tempo: the onsets' own (live/midi/tempo.py)
    stats: TrackerStats = field(default_factory=TrackerStats)
    tempo_estimate: TempoEstimate | None = None
    tempo_history: deque[tuple[float, float, float]] = field(
        default_factory=lambda: deque(maxlen=TEMPO_HISTORY))   # (t, bpm, confidence) as it changed

    _sounding: _Sounding | None = None
    _closed: deque[Note] = field(default_factory=deque)  # Notes waiting for their beat window
    _rhythm_onsets: deque[float] = field(default_factory=lambda: deque(maxlen=_MAX_RHYTHM_ONSETS))
    _last_end_s: float | None = None
    _last_sixteenth_s: float = 0.125
    _tempo_from_meta: bool = False
    _clock_count: int = 0
    _clock_running: bool = True
    _clock_times: deque[float] = field(default_factory=lambda: deque(maxlen=CLOCKS_PER_QUARTER + 1))
    _clocks_per_beat: int = CLOCKS_PER_QUARTER
    _metre_anchor: int = 0            # the clock count the time signature took effect at
    _metre_onsets: deque[float] = field(default_factory=lambda: deque(maxlen=_MAX_RHYTHM_ONSETS))
    _last_forgotten_rhythm_s: float = float("-inf")   # the latest rhythm onset forgotten
    _coincided: deque[bool] = field(default_factory=lambda: deque(maxlen=COINCIDE_NOTES))
    _grid_coincided: deque[bool] = field(default_factory=lambda: deque(maxlen=COINCIDE_NOTES))
    _grid_spans: deque[float] = field(default_factory=lambda: deque(maxlen=COINCIDE_NOTES))
    _met_spans: deque[float] = field(default_factory=lambda: deque(maxlen=COINCIDE_NOTES))
    _last_class: tuple[float, bool, bool] | None = None   # (onset, on the metre, met off it)
    _decided: deque[tuple[float, str]] = field(default_factory=lambda: deque(maxlen=COINCIDE_NOTES))
    _announced_s: float = float("-inf")   # onset of the last note ``onsets`` handed over
    _tempo_heard: TempoState = field(default_factory=TempoState)
    _tempo_from_clock: bool = False

    # --- input ---------------------------------------------------------------

    @property
    def idle(self) -> bool:
        """Nothing sounds and nothing waits: every note played has been handed over."""
        return self._sounding is None and not self._closed

    @property
    def sixteenth_s(self) -> float:
        return sixteenth_seconds(self.tempo_bpm)

    @property
    def tempo_source(self) -> str:
        """Where ``tempo_bpm`` comes from: fixed, meta (a file), clock, estimate or default."""
        if self.fixed_tempo:
            return "fixed"
        if self._tempo_from_meta:
            return "meta"
        if self._tempo_from_clock:
            return "clock"
        return "estimate" if self.tempo_estimate is not None else "default"

    def _onset_heard(self, t: float, rhythm: bool) -> None:
        """The player's tempo, from this onset and those before (MIDI clock,
        a tempo meta and a fixed tempo win)."""
        self._tempo_heard = heard(self._tempo_heard, t, rhythm)
        if self.fixed_tempo or self._tempo_from_meta or self._tempo_from_clock:
            return
        found = estimate(self._tempo_heard, t)
        if found is None:
            return
        self.tempo_estimate = found
        self.tempo_bpm = found.bpm
        history = self.tempo_history
        if not history or abs(found.bpm / history[-1][1] - 1.0) > TEMPO_CHANGE:
            history.append((t, found.bpm, found.confidence))

    @property
    def hears_tempo(self) -> bool:
        """The tempo is the onsets' own (``tempo_auto``, and no clock or tempo meta came)."""
        return self.tempo_auto and not (self._tempo_from_meta or self._tempo_from_clock)

    def retimed(self, note: Note) -> Note:
        """``note`` with its sixteenths counted at the tempo heard now
        (``hears_tempo``; else as it is): a note timed at the default or at
        an estimate from its first few onsets, told what more onsets say."""
        sixteenth_s = self.sixteenth_s
        if not self.hears_tempo or sixteenth_s == note.sixteenth_s:
            return note
        return replace(note, duration=min(MAX_DURATION, note.duration_s / sixteenth_s),
                       sixteenth_s=sixteenth_s)

    def feed(self, t: float, msg: Any) -> None:
        """Take one mido message (or meta message) stamped at ``t`` seconds."""
        self.stats.messages += 1
        kind = msg.type
        if kind == "note_on" or kind == "note_off":
            channel = msg.channel
            is_on = kind == "note_on" and msg.velocity > 0
            if self.tempo_auto and is_on and channel in (self.melody, self.rhythm):
                self._onset_heard(t, channel == self.rhythm)
            if channel == self.melody:
                if is_on:
                    self._melody_on(t, msg.note, msg.velocity)
                else:
                    self._melody_off(t, msg.note)
            if is_on and channel == self.rhythm:
                self._rhythm_onsets.append(t)
        elif kind == "control_change":
            if msg.control in NOTES_OFF_CONTROLS and msg.channel == self.melody \
                    and self._sounding is not None:
                self._close(self._sounding, t)    # All Notes Off: a DAW's stop, a lost input
            else:
                self.stats.ignored += 1
        elif kind == "clock":
            self._clock(t)
        elif kind == "start":
            self._clock_count = 0
            self._metre_anchor = 0
            self._clock_running = True
            self._clock_times.clear()
        elif kind == "continue":
            self._clock_running = True
        elif kind == "stop":
            self._clock_running = False
            self._clock_times.clear()
        elif kind == "songpos":
            self._clock_count = msg.pos * SPP_CLOCKS
        elif kind == "clock_at":
            self._clock_count = msg.count
            self._clock_times.clear()    # the clocks between were not sent: no rate across them
        elif kind == "set_tempo":
            if not self.fixed_tempo:
                self.tempo_bpm = min(400.0, max(20.0, 60_000_000 / max(1, msg.tempo)))
                self._tempo_from_meta = True
        elif kind == "time_signature":
            self._clocks_per_beat = _clocks_per_beat(msg.numerator, msg.denominator)
            # a new metre starts its bar here: at the clock that came with it
            # (a file source may send that clock just before the meta or just after)
            came_with = bool(self._clock_times) and t - self._clock_times[-1] <= SAME_CLOCK_S
            self._metre_anchor = self._clock_count - came_with
            if came_with:
                self._grid_beat(self._clock_times[-1])
        else:
            self.stats.ignored += 1

    def _clock(self, t: float) -> None:
        if not self._clock_running:
            return
        if (self._clock_count - self._metre_anchor) % self._clocks_per_beat == 0:
            self._grid_beat(t)
        self._clock_count += 1
        times = self._clock_times
        times.append(t)
        if not (self.fixed_tempo or self._tempo_from_meta) and len(times) >= 7:
            span = times[-1] - times[0]
            if span > 0:
                bpm = 60.0 * (len(times) - 1) / (CLOCKS_PER_QUARTER * span)
                self.tempo_bpm = min(400.0, max(20.0, bpm))
                self._tempo_from_clock = True

    def _grid_beat(self, t: float) -> None:
        """A beat of the metre at ``t``: with no rhythm channel, a rhythm onset."""
        onsets = self._rhythm_onsets if self.rhythm is None else self._metre_onsets
        wanted = self.rhythm is None or self.metre_beats != "never"
        if wanted and (not onsets or onsets[-1] != t):
            onsets.append(t)

    def _melody_on(self, t: float, pitch: int, velocity: int) -> None:
        cur = self._sounding
        if cur is not None:
            if t - cur.onset_s <= self.chord_window_s:
                self.stats.chord_merged += 1
                if pitch > cur.pitch:  # skyline: the chord keeps its top note
                    cur.pitch, cur.velocity = pitch, velocity
                return
            self._close(cur, t)  # a new onset ends the sounding melody note
        self._rest_before(t)
        self._sounding = _Sounding(t, pitch, velocity, self.sixteenth_s)

    def _melody_off(self, t: float, pitch: int) -> None:
        cur = self._sounding
        if cur is not None and cur.pitch == pitch:
            self._close(cur, t)

    def _close(self, cur: _Sounding, end_s: float) -> None:
        self._sounding = None
        duration = min(MAX_DURATION, max(0.0, (end_s - cur.onset_s) / cur.sixteenth_s))
        intensity = min(MAX_INTENSITY, max(0, cur.velocity))
        self._closed.append(Note(cur.onset_s, cur.pitch, duration, intensity, False, False,
                                 cur.sixteenth_s))
        self._last_end_s = end_s
        self._last_sixteenth_s = cur.sixteenth_s

    def _rest_before(self, onset_s: float) -> None:
        last = self._last_end_s
        if last is None:
            return
        self._last_end_s = None
        gap = (onset_s - last) / self._last_sixteenth_s
        if gap >= 1.0:
            self._closed.append(Note(last, None, min(MAX_DURATION, gap), 0, False, True,
                                     self._last_sixteenth_s))

    # --- output --------------------------------------------------------------

    def advance(self, now: float) -> list[Note]:
        """The notes that became final by ``now``, in onset order."""
        cur = self._sounding
        if cur is not None and now - cur.onset_s >= self.max_note_s:
            self.stats.stuck_closed += 1
            self._close(cur, cur.onset_s + self.max_note_s)
        last = self._last_end_s
        if (self._sounding is None and last is not None
                and now - last >= MAX_DURATION * self._last_sixteenth_s):
            self._rest_before(now)  # a long silence: the rest is as long as it can be
        wait = max(self.beat_window_s, self.chord_window_s)
        out: list[Note] = []
        closed = self._closed
        while closed and (closed[0].is_rest or closed[0].onset_s + wait <= now):
            out.append(self._finish(closed.popleft()))
        self._forget_rhythm_before(closed[0].onset_s if closed else
                                   (self._sounding.onset_s if self._sounding else now))
        return out

    def sounding_since(self) -> float | None:
        """The onset of the melody note sounding now, if one is."""
        return self._sounding.onset_s if self._sounding is not None else None

    def onset_due_s(self) -> float:
        """When ``onsets`` next has a pitched note to hand over by time alone
        (its chord and beat windows passed); inf if none waits."""
        first = float("inf")
        for note in (*self._closed, self._sounding):
            if note is not None and note.onset_s > self._announced_s and note.onset_s < first:
                first = note.onset_s
        return first + max(self.beat_window_s, self.chord_window_s)

    def onsets(self, now: float) -> list[Note]:
        """The notes begun by ``now`` and not handed over yet, each once, in
        onset order, as soon as its pitch (the chord window) and ``is_beat``
        (the beat window) are settled: a pitched note ``wait`` after its onset,
        however long it sounds, a rest when the next note begins. A note still
        sounding is provisional: its ``duration`` is how long it has sounded.
        The reactive performer (live/runtime/reactive.py) plays from these;
        ``advance`` still hands over every note once final."""
        cur = self._sounding
        announced = self._announced_s
        if (cur is None or cur.onset_s <= announced) and \
                all(note.onset_s <= announced for note in self._closed):
            return []            # every note begun is handed over (most calls: the worker's tick)
        wait = max(self.beat_window_s, self.chord_window_s)
        out: list[Note] = []
        candidates = list(self._closed)
        if cur is not None:
            duration = min(MAX_DURATION, max(0.0, (now - cur.onset_s) / cur.sixteenth_s))
            candidates.append(Note(cur.onset_s, cur.pitch, duration,
                                   min(MAX_INTENSITY, max(0, cur.velocity)), False, False,
                                   cur.sixteenth_s))
        for note in candidates:
            if note.onset_s <= self._announced_s:
                continue
            if not note.is_rest:
                if note.onset_s + wait > now:
                    break
                note = self._with_beat(note)
            self._announced_s = note.onset_s
            out.append(note)
        return out

    def flush(self, end_s: float) -> list[Note]:
        """End of input at ``end_s``: close what still sounds and hand over all."""
        cur = self._sounding
        if cur is not None:
            self._close(cur, min(end_s, cur.onset_s + self.max_note_s))
        self._last_end_s = None  # no trailing rest: the music simply ended
        return self.advance(float("inf"))

    def _finish(self, note: Note) -> Note:
        if note.is_rest:
            self.stats.rests += 1
            return note
        self.stats.notes += 1
        return self._with_beat(note)

    def _with_beat(self, note: Note) -> Note:
        source = self._beat_source(note.onset_s, note.sixteenth_s)
        if not source:
            return note
        return Note(note.onset_s, note.pitch, note.duration, note.intensity, True, False,
                    note.sixteenth_s, source)

    def _beat_source(self, onset_s: float, sixteenth_s: float) -> str:
        """RHYTHM, METRE or "" for the melody onset at ``onset_s``: decided once
        (``onsets`` and ``advance`` may both ask), from what arrived by the
        end of its beat window, so the answer does not depend on when it is asked."""
        for decided_s, source in reversed(self._decided):
            if decided_s == onset_s:
                return source
        lo, hi = onset_s - self.beat_window_s, onset_s + self.beat_window_s
        met = any(lo <= r <= hi for r in self._rhythm_onsets)
        on_grid = any(lo <= m <= hi for m in self._metre_onsets)
        last = self._last_class
        if last is not None and onset_s > last[0]:      # the note before: now its span is known
            if last[1]:
                self._grid_spans.append(onset_s - last[0])
            elif last[2]:
                self._met_spans.append(onset_s - last[0])
        self._last_class = (onset_s, on_grid, met and not on_grid)
        off_metre = self._off_metre()
        source = (RHYTHM if self.rhythm is not None else METRE) if met else ""
        if on_grid and (off_metre or not met and self._metre_applies(onset_s, sixteenth_s)):
            source = METRE
        elif off_metre:
            source = ""             # the rhythm part's off-beats are not the ictus
        if source == METRE:
            self.stats.metre_beats += 1
        if self.rhythm is not None:
            self._coincided.append(met)
            if on_grid and not self._rhythm_silent(onset_s, sixteenth_s):
                self._grid_coincided.append(met)
        self._decided.append((onset_s, source))
        return source

    def _off_metre(self) -> bool:
        """The rhythm part plays off the metre's beats: it met (almost) none of
        the recent melody notes on them (``metre_beats`` auto)."""
        judged = len(self._grid_coincided)
        if not (self.rhythm is not None and self.metre_beats == "auto"
                and judged >= GRID_MIN_NOTES and sum(self._grid_coincided) < RARELY_SHARE * judged):
            return False
        grid, met = self._grid_spans, self._met_spans
        # the melody's stress where the rhythm part plays: the bar lines are off
        return not (grid and met and sum(met) / len(met) > sum(grid) / len(grid))

    def _metre_applies(self, onset_s: float, sixteenth_s: float) -> bool:
        if self.rhythm is None or self.metre_beats == "never":
            return False
        if self.metre_beats == "always":
            return True
        judged = len(self._coincided)
        if judged >= COINCIDE_MIN_NOTES and sum(self._coincided) < RARELY_SHARE * judged:
            return True
        return self._rhythm_silent(onset_s, sixteenth_s)

    def _rhythm_silent(self, onset_s: float, sixteenth_s: float) -> bool:
        """The rhythm part has played nothing for SILENT_BEATS metre beats by
        the end of the beat window of the melody onset at ``onset_s``."""
        hi = onset_s + self.beat_window_s
        latest = max((r for r in self._rhythm_onsets if r <= hi),
                     default=self._last_forgotten_rhythm_s)
        beat_s = self._clocks_per_beat / CLOCKS_PER_QUARTER * 4.0 * sixteenth_s  # the tempo at the onset
        return latest < onset_s - SILENT_BEATS * beat_s

    def _forget_rhythm_before(self, onset_s: float) -> None:
        horizon = onset_s - self.beat_window_s - 1e-6
        onsets = self._rhythm_onsets
        while onsets and onsets[0] < horizon:
            self._last_forgotten_rhythm_s = onsets.popleft()
        metre = self._metre_onsets
        while metre and metre[0] < horizon:
            metre.popleft()


def tracker_from_config(config: Mapping[str, Any] | None, melody: int, rhythm: int | None,
                        fixed_bpm: float | None = None, tempo_auto: bool = False) -> NoteTracker:
    """The tracker the ``midi`` section of ``config`` describes, for mido
    channels ``melody`` and ``rhythm``; ``fixed_bpm`` pins the tempo (no tempo
    meta or MIDI clock changes it); ``tempo_auto``: until a clock or a tempo
    meta says otherwise, the tempo is estimated from the onsets."""
    midi = MidiSection.from_config(config)
    return NoteTracker(melody=melody, rhythm=rhythm, tempo_bpm=fixed_bpm or midi.tempo_bpm,
                       fixed_tempo=fixed_bpm is not None, tempo_auto=tempo_auto and not fixed_bpm,
                       **{key: getattr(midi, key) for key in TRACKER_KEYS})


def retune_tracker(tracker: NoteTracker, config: Mapping[str, Any]) -> None:
    """Give a running tracker the ``TRACKER_KEYS`` of a new config."""
    midi = MidiSection.from_config(config)
    for key in TRACKER_KEYS:
        setattr(tracker, key, getattr(midi, key))


def _clocks_per_beat(numerator: int, denominator: int) -> int:
    quarter_fraction = 4 / max(1, denominator)
    clocks = round(CLOCKS_PER_QUARTER * quarter_fraction)
    if denominator >= 8 and numerator % 3 == 0 and numerator > 3:
        clocks *= 3  # compound metre: the beat is a dotted note
    return max(1, clocks)
