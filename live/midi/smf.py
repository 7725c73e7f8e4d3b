"""Tolerant Standard MIDI File reader (docs/DESIGN.md §8, docs/CONTRACTS.md "live.midi.smf").

mido's own file parser aborts on files the SMF spec or common practice allows
(an unknown chunk, a track cut one byte short, running status across a sysex)
and misreads others (an SMPTE division becomes a negative ticks_per_beat), so
this module walks the bytes itself and builds each message with mido's
constructors. Whatever is tolerated becomes a warning string on the result;
whatever cannot be read raises ``MidiFileError``, one line naming the file and
the cause. No input makes it raise anything else, loop, or allocate more than
a small multiple of the file: every length is checked against the bytes that
are really there before it is used, and files and event counts are capped.

    data = read_midi("song.mid")
    for event in data.events:          # all tracks, merged in time order
        event.tick, event.time_s, event.message
    data.seconds_at(960)               # the tempo map
"""
from __future__ import annotations

import logging
import os
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass
from operator import itemgetter

import mido

from live.errors import MidiFileError

__all__ = ["MAX_EVENTS", "MAX_FILE_BYTES", "MidiData", "TimedMessage", "read_midi",
           "read_midi_bytes"]

log = logging.getLogger(__name__)

MAX_FILE_BYTES = 32 * 1024 * 1024  # far beyond any song
MAX_EVENTS = 1_000_000   # ~350 bytes of Python objects each: a few hundred MB at worst
MAX_WARNINGS = 100       # then one line counts the rest
DEFAULT_TEMPO = 500_000  # microseconds per quarter note: 120 bpm, the SMF default
SMPTE_FPS = {24: 24.0, 25: 25.0, 29: 29.97, 30: 30.0}  # 29 is 29.97 drop-frame

# Sort classes at equal ticks: note-offs first (so a repeated note is released
# before it is struck again), End-of-Track last, the rest in file order.
_OFF, _OTHER, _EOT = 0, 1, 2
_FIRST = itemgetter(0)
# (sort key, tick, message): what a track reader yields, merged and sorted on the key
_Keyed = tuple[int, int, "mido.Message | mido.MetaMessage"]

# Channel voice messages by high nibble: mido type and the names of the data bytes.
_VOICE = {0x80: ("note_off", ("note", "velocity")), 0x90: ("note_on", ("note", "velocity")),
          0xA0: ("polytouch", ("note", "value")), 0xB0: ("control_change", ("control", "value")),
          0xC0: ("program_change", ("program",)), 0xD0: ("aftertouch", ("value",)),
          0xE0: ("pitchwheel", ())}  # pitch is built from both bytes
# System Common messages have no place in a file, but their sizes are known,
# so they can be stepped over; 0xF4/0xF5 are undefined and cannot.
_COMMON_SIZE = {0xF1: 1, 0xF2: 2, 0xF3: 1, 0xF6: 0}

# Repeatable faults inside a track, reported once per track with a count.
_TOLERATED = {
    "carried": "running status carried across a meta or sysex event",
    "realtime": "System Real-Time byte skipped (not allowed in a file)",
    "common": "System Common message skipped (not allowed in a file)",
    "meta": "malformed meta event dropped",
    "sysex": "sysex with a status byte inside dropped",
}

_KEYS = (("Cb", "Gb", "Db", "Ab", "Eb", "Bb", "F", "C", "G", "D", "A", "E", "B", "F#", "C#"),
         ("Abm", "Ebm", "Bbm", "Fm", "Cm", "Gm", "Dm", "Am", "Em", "Bm", "F#m", "C#m", "G#m",
          "D#m", "A#m"))  # by sharps - flats, -7..7; major then minor


def _text(kind: str, attr: str) -> Callable[[bytes], mido.MetaMessage]:
    # latin-1 maps every byte, so no text meta can fail to decode (mido's choice too)
    return lambda b: mido.MetaMessage(kind, **{attr: b.decode("latin-1")})


def _key_signature(b: bytes) -> mido.MetaMessage | None:
    sharps = b[0] - 256 if b[0] > 127 else b[0]
    if not (-7 <= sharps <= 7 and b[1] in (0, 1)):
        return None
    return mido.MetaMessage("key_signature", key=_KEYS[b[1]][sharps + 7])


def _smpte_offset(b: bytes) -> mido.MetaMessage | None:
    rate = (24, 25, 29.97, 30, None, None, None, None)[b[0] >> 5]
    if rate is None:
        return None
    return mido.MetaMessage("smpte_offset", frame_rate=rate, hours=b[0] & 0x1F, minutes=b[1],
                            seconds=b[2], frames=b[3], sub_frames=b[4])


# Meta type -> (minimum data length, builder returning None when malformed).
# Other types are legal but of no use here and are dropped without a warning.
_META: dict[int, tuple[int, Callable[[bytes], mido.MetaMessage | None]]] = {
    0x00: (0, lambda b: mido.MetaMessage("sequence_number",
                                         number=(b[0] << 8 | b[1]) if len(b) >= 2 else 0)),
    **{byte: (0, _text(kind, "name" if kind.endswith("name") else "text")) for byte, kind in (
        (1, "text"), (2, "copyright"), (3, "track_name"), (4, "instrument_name"), (5, "lyrics"),
        (6, "marker"), (7, "cue_marker"), (9, "device_name"))},
    0x20: (1, lambda b: mido.MetaMessage("channel_prefix", channel=b[0])),
    0x21: (0, lambda b: mido.MetaMessage("midi_port", port=b[0] if b else 0)),
    # a tempo of 0 would stop the clock for the rest of the file
    0x51: (3, lambda b: (mido.MetaMessage("set_tempo", tempo=b[0] << 16 | b[1] << 8 | b[2])
                         if b[:3] != b"\0\0\0" else None)),
    0x54: (5, _smpte_offset),
    0x58: (4, lambda b: mido.MetaMessage("time_signature", numerator=b[0],
                                         denominator=2 ** b[1], clocks_per_click=b[2],
                                         notated_32nd_notes_per_beat=b[3])),
    0x59: (2, _key_signature),
    0x7F: (0, lambda b: mido.MetaMessage("sequencer_specific", data=tuple(b))),
}


@dataclass(frozen=True, slots=True)
class TimedMessage:
    """One message at its absolute ``tick`` and ``time_s`` (``message.time`` is 0)."""

    tick: int
    time_s: float
    message: mido.Message | mido.MetaMessage


@dataclass(frozen=True, slots=True)
class MidiData:
    """A whole file: ``events`` of all tracks merged in time order (stable; at
    equal ticks note-offs come before note-ons). ``warnings`` says what was
    tolerated. ``tempo_map`` holds ``(tick, seconds, seconds_per_tick)`` from
    each tempo change on (empty means 120 bpm throughout). For an SMPTE file
    ``smpte_fps`` is the frame rate, times ignore set_tempo, and
    ``ticks_per_beat`` is the ticks in half a second (a beat at 120 bpm)."""

    path: str
    format: int
    ticks_per_beat: int
    events: tuple[TimedMessage, ...]
    duration_s: float
    warnings: tuple[str, ...] = ()
    tempo_map: tuple[tuple[int, float, float], ...] = ()
    smpte_fps: float | None = None

    def seconds_at(self, tick: float) -> float:
        """Seconds from the start of the file to ``tick`` (fractional ticks allowed)."""
        if not self.tempo_map:
            return tick * DEFAULT_TEMPO / 1e6 / self.ticks_per_beat
        i = bisect_right(self.tempo_map, tick, key=_FIRST) - 1
        start, seconds, per_tick = self.tempo_map[max(i, 0)]
        return seconds + (tick - start) * per_tick


def read_midi(path: str | os.PathLike[str]) -> MidiData:
    """Read a Standard MIDI File; ``MidiFileError`` if it cannot be read."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)  # never more than the cap, whatever the size
    except OSError as err:
        raise MidiFileError(name, f"cannot read file ({err.strerror or err})") from None
    return read_midi_bytes(data, name)


def read_midi_bytes(data: bytes, name: str) -> MidiData:
    """Parse the bytes of a Standard MIDI File; ``name`` goes into messages."""
    try:
        return _Reader(bytes(data), name).read()
    except MidiFileError:
        raise
    except (IndexError, KeyError, ValueError, TypeError, OverflowError) as err:
        # A bug here must still give the user one line, not a traceback (docs/DESIGN.md §8).
        log.debug("reader error on %s", name, exc_info=True)
        detail = " ".join(str(err).split())
        raise MidiFileError(name, f"reader error ({type(err).__name__}: {detail})") from err


class _Cut(Exception):
    """The event being read runs past the bytes of its track."""


class _Reader:
    """One parse: the bytes, the name, and the warnings gathered so far."""

    def __init__(self, data: bytes, name: str) -> None:
        self.data = data
        self.name = name
        self.warnings: list[str] = []
        self.unsaid = 0        # warnings beyond MAX_WARNINGS
        self.count = 0         # events kept so far, all tracks
        self.cache: dict[int, mido.Message] = {}  # validated prototypes by packed bytes

    def warn(self, text: str) -> None:
        if len(self.warnings) < MAX_WARNINGS:
            self.warnings.append(text)
        else:
            self.unsaid += 1

    def fail(self, cause: str) -> MidiFileError:
        return MidiFileError(self.name, cause)

    # --- chunks --------------------------------------------------------------

    def read(self) -> MidiData:
        data, size = self.data, len(self.data)
        if size == 0:
            raise self.fail("empty file (0 bytes)")
        if size > MAX_FILE_BYTES:
            raise self.fail(f"file larger than the {MAX_FILE_BYTES // 2**20} MB limit")
        if data[:4] != b"MThd":
            raise self.fail("not a MIDI file (no MThd header)")
        if size < 14:
            raise self.fail(f"MThd header cut short ({size} bytes in the file)")
        length = int.from_bytes(data[4:8], "big")
        fmt, ntracks, division = (int.from_bytes(data[i:i + 2], "big") for i in (8, 10, 12))
        if length < 6:
            raise self.fail(f"MThd length {length} (must be at least 6)")
        if length > 6:  # the spec: later versions may add fields; skip what we don't know
            self.warn(f"MThd length {length} (expected 6): skipped {length - 6} extra header bytes")
        tpb, fps, per_frame = self._division(division)
        if fmt > 2:
            self.warn(f"unknown format {fmt}: read as format 1")
            fmt = 1

        tracks = self._chunks(8 + length)
        if not tracks:
            raise self.fail("no MTrk track chunk" + self._hint())
        if len(tracks) != ntracks:
            self.warn(f"header says {ntracks} tracks, found {len(tracks)}")
        if fmt == 0 and len(tracks) > 1:
            self.warn(f"format 0 with {len(tracks)} tracks: merged like format 1")
        elif fmt == 2:
            self.warn(f"format 2 (independent sequences): {len(tracks)} tracks merged like format 1")

        merged: list[_Keyed] = []
        for index, (start, end, clipped) in enumerate(tracks):
            merged += self._track(index, start, end, clipped)
        if not merged:
            raise self.fail(f"no events in {len(tracks)} track chunk(s)" + self._hint())
        merged.sort(key=_FIRST)  # stable: tracks in file order, each in its own order
        events, tempo_map = self._timing(merged, tpb, fps * per_frame if fps else None)
        if self.unsaid:
            self.warnings.append(f"... and {self.unsaid} more warnings")
        return MidiData(self.name, fmt, tpb, events, events[-1].time_s, tuple(self.warnings),
                        tempo_map, fps)

    def _division(self, division: int) -> tuple[int, float | None, int]:
        """(ticks_per_beat, SMPTE frames per second or None, ticks per frame)."""
        if division & 0x8000:  # SMPTE: negative frame rate, then ticks per frame
            rate, per_frame = 256 - (division >> 8), division & 0xFF
            fps = SMPTE_FPS.get(rate)
            if fps is None:
                raise self.fail(f"SMPTE division with {rate} frames/s "
                                "(only 24, 25, 29.97, 30 exist)")
            if per_frame == 0:
                raise self.fail(f"SMPTE division with {rate} frames/s and 0 ticks per frame")
            return max(1, round(fps * per_frame * DEFAULT_TEMPO / 1e6)), fps, per_frame
        if division == 0:
            raise self.fail("division of 0 ticks per beat")
        return division, None, 0

    def _chunks(self, pos: int) -> list[tuple[int, int, bool]]:
        """(start, end, clipped) of each MTrk body; other chunks are skipped."""
        data, size = self.data, len(self.data)
        tracks = []
        while pos < size:
            kind = data[pos:pos + 4]
            if size - pos < 8 or not all(0x20 <= c < 0x7F for c in kind):
                # not a chunk (padding or garbage); stepping on could only find noise
                self.warn(f"trailing bytes after the last chunk: {size - pos} at offset {pos}")
                break
            length = int.from_bytes(data[pos + 4:pos + 8], "big")
            start, end = pos + 8, pos + 8 + length
            if kind != b"MTrk":
                past = ", past the end of the file" if end > size else ""
                self.warn(f"skipped unknown chunk {kind!r} ({length} bytes{past})")
            else:
                if end > size:
                    self.warn(f"track chunk at offset {pos} claims {length} bytes but the file "
                              f"ends after {size - start}: read what is there")
                tracks.append((start, min(end, size), end > size))
            pos = end
        return tracks

    def _hint(self) -> str:
        return f" ({'; '.join(self.warnings[:3])})" if self.warnings else ""

    # --- events --------------------------------------------------------------

    def _vlq(self, pos: int, end: int, track: int) -> tuple[int, int]:
        """A variable-length quantity at ``pos``: (value, next position)."""
        data, value, first = self.data, 0, pos
        while True:
            if pos >= end:
                raise _Cut
            byte = data[pos]
            pos += 1
            value = (value << 7) | (byte & 0x7F)
            if byte < 0x80:
                return value, pos
            if pos - first == 4:
                raise self.fail(f"track {track}: variable-length number longer than 4 bytes "
                                f"at offset {first}")

    def _track(self, index: int, pos: int, end: int, clipped: bool) -> list[_Keyed]:
        """The (sort key, tick, message) of one track, its faults noted as warnings."""
        data, cache, vlq = self.data, self.cache, self._vlq
        budget = MAX_EVENTS - self.count
        out: list[_Keyed] = []
        faults: dict[str, list[int]] = {}  # kind -> [count, first offset]
        tick = 0
        status = 0       # running status: the last channel status byte, 0 = none
        stale = False    # a meta/sysex came since: the spec cancels running status there
        eot = False
        try:
            while pos < end:
                start = pos
                if data[pos] < 0x80:
                    tick += data[pos]
                    pos += 1
                else:
                    delta, pos = vlq(pos, end, index)
                    tick += delta
                if pos >= end:
                    raise _Cut
                first = data[pos]
                if first < 0x80:
                    if not status:
                        raise self.fail(f"track {index}: data byte 0x{first:02X} with no "
                                        f"running status at offset {pos}")
                    if stale:
                        stale = False
                        faults.setdefault("carried", [0, pos])[0] += 1
                elif first < 0xF0:
                    status = first
                    stale = False
                    pos += 1
                else:
                    if first < 0xF8 or first == 0xFF:  # real-time bytes leave it alone
                        stale = True
                    message, pos = self._system(index, first, pos, end, faults)
                    if message is None:
                        continue
                    if message.type == "end_of_track":
                        out.append((tick * 4 + _EOT, tick, message))
                        eot = True
                        break
                    out.append((tick * 4 + _OTHER, tick, message))
                    if len(out) > budget:
                        break
                    continue
                # a channel voice message: one or two data bytes
                size = 1 if 0xC0 <= status < 0xE0 else 2
                if pos + size > end:
                    raise _Cut
                a = data[pos]
                b = data[pos + 1] if size == 2 else 0
                if (a | b) & 0x80:
                    raise self.fail(f"track {index}: status byte where a data byte belongs "
                                    f"at offset {pos} (after status 0x{status:02X})")
                pos += size
                packed = status << 16 | a << 8 | b
                proto = cache.get(packed)
                if proto is None:
                    proto = cache[packed] = _voice(status, a, b)
                # a copy per event: mido messages allow setting .time, so none is shared
                message = proto.copy()
                off = status < 0x90 or (status < 0xA0 and b == 0)
                out.append((tick * 4 + (_OFF if off else _OTHER), tick, message))
                if len(out) > budget:
                    break
        except _Cut:
            where = "the file ends" if clipped else "its chunk ends"
            self.warn(f"track {index}: last event at offset {start} is cut off where "
                      f"{where}: dropped")
        if len(out) > budget:
            raise self.fail(f"more than {MAX_EVENTS} events: too large to load")
        self.count += len(out)
        for kind, (n, offset) in faults.items():
            more = f" (and {n - 1} more)" if n > 1 else ""
            self.warn(f"track {index}: {_TOLERATED[kind]} at offset {offset}{more}")
        if eot and pos < end:
            self.warn(f"track {index}: {end - pos} bytes after End-of-Track ignored")
        elif not eot:
            self.warn(f"track {index}: no End-of-Track event")
        return out

    def _system(self, index: int, first: int, pos: int, end: int,
                faults: dict[str, list[int]]) -> tuple[mido.MetaMessage | mido.Message | None, int]:
        """The meta, sysex or stray system event at ``pos``: (message or None, next position)."""
        data, start = self.data, pos
        if first >= 0xF8 and first != 0xFF:  # real-time: a single byte, nothing follows
            faults.setdefault("realtime", [0, pos])[0] += 1
            return None, pos + 1
        if first in _COMMON_SIZE:
            pos += 1 + _COMMON_SIZE[first]
            if pos > end:
                raise _Cut
            faults.setdefault("common", [0, start])[0] += 1
            return None, pos
        if first in (0xF4, 0xF5):
            raise self.fail(f"track {index}: illegal status byte 0x{first:02X} "
                            f"at offset {pos} (undefined, its length cannot be known)")
        if first == 0xFF:
            if pos + 2 > end:
                raise _Cut
            kind = data[pos + 1]
            length, pos = self._vlq(pos + 2, end, index)
        else:  # 0xF0 sysex or 0xF7 escape: a length, then the bytes
            length, pos = self._vlq(pos + 1, end, index)
        if pos + length > end:
            raise _Cut
        body = data[pos:pos + length]
        pos += length
        if first == 0xF7:
            return None, pos  # escapes carry raw bytes for a device, nothing for motion
        if first == 0xF0:
            inner = body[:-1] if body.endswith(b"\xf7") else body
            if any(c > 0x7F for c in inner):
                faults.setdefault("sysex", [0, start])[0] += 1
                return None, pos
            return mido.Message("sysex", data=inner), pos
        if kind == 0x2F:
            return mido.MetaMessage("end_of_track"), pos
        spec = _META.get(kind)
        if spec is None:
            return None, pos
        try:
            message = spec[1](body) if len(body) >= spec[0] else None
        except (ValueError, TypeError):  # mido's checks refuse a value
            message = None
        if message is None:
            faults.setdefault("meta", [0, start])[0] += 1
        return message, pos

    # --- time ----------------------------------------------------------------

    def _timing(self, merged: list[_Keyed], tpb: int, ticks_per_s: float | None
                ) -> tuple[tuple[TimedMessage, ...], tuple[tuple[int, float, float], ...]]:
        """Seconds for every event; set_tempo from any track applies to all (format 1)."""
        smpte = ticks_per_s is not None
        per_tick = 1.0 / ticks_per_s if ticks_per_s is not None else DEFAULT_TEMPO / 1e6 / tpb
        seg_tick, seg_s = 0, 0.0
        tempo_map = [(0, 0.0, per_tick)]
        events: list[TimedMessage] = []
        append = events.append
        for _, tick, message in merged:
            t = seg_s + (tick - seg_tick) * per_tick
            if not smpte and message.type == "set_tempo":
                seg_tick, seg_s, per_tick = tick, t, message.tempo / 1e6 / tpb
                if tempo_map[-1][0] == tick:  # the later of two changes at one tick wins
                    tempo_map.pop()
                tempo_map.append((tick, t, per_tick))
            append(TimedMessage(tick, t, message))
        return tuple(events), tuple(tempo_map)


def _voice(status: int, a: int, b: int) -> mido.Message:
    kind, names = _VOICE[status & 0xF0]
    channel = status & 0x0F
    if kind == "pitchwheel":
        return mido.Message(kind, channel=channel, pitch=(b << 7 | a) - 8192)
    return mido.Message(kind, channel=channel, **dict(zip(names, (a, b), strict=False)))
