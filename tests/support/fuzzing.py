"""Seeded mutation helpers for tests/test_fuzz.py.

Standard MIDI File mutators work on a ``Layout``: a tolerant scan of where the
structure of a file lies (header fields, chunk ids and lengths, event starts,
status bytes, variable-length numbers), so that a mutation can aim at a
boundary instead of landing in note data most of the time. Every mutator is a
pure function of (bytes, layout, rng, a second file for splicing), so a case is
reproduced from its seed alone.

Also here: a per-case watchdog (``deadline``) that turns a hang into a failure
naming the case, and a port-like framer for raw MIDI byte streams.
"""
from __future__ import annotations

import random
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import mido

# Byte values that mean something to a MIDI parser: data/status edges,
# sysex start/end, undefined system bytes, real-time, meta, End-of-Track, tempo.
INTERESTING = (0x00, 0x01, 0x7F, 0x80, 0x81, 0x8F, 0x90, 0xC0, 0xE0, 0xF0, 0xF1, 0xF2,
               0xF4, 0xF5, 0xF7, 0xF8, 0xFD, 0xFE, 0xFF, 0x2F, 0x51, 0x58, 0x59)
# Lengths a lying chunk header might carry (besides off-by-one of the truth).
LYING_LENGTHS = (0, 1, 5, 6, 7, 0x7F, 0x80, 0xFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF)
# Variable-length numbers a corrupt writer might leave: over-long (5 bytes), the
# largest legal one, a legal but non-minimal one, and a continuation that never ends.
BAD_VLQS = (b"\x80\x80\x80\x80\x00", b"\xff\xff\xff\x7f", b"\x80\x00", b"\x81\x80\x80\x00",
            b"\xff\xff\xff\xff", b"\x8f\xff\xff\xff\x7f", b"\x80")


# --- layout ------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class Chunk:
    start: int      # offset of the 4-byte id
    kind: bytes
    length: int     # what the length field says
    end: int        # where the body really ends (clipped to the file)


@dataclass(slots=True)
class Layout:
    """Where the structure of one file lies; offsets by kind of boundary."""

    chunks: list[Chunk] = field(default_factory=list)
    marks: dict[str, list[int]] = field(default_factory=dict)
    vlqs: list[tuple[int, int]] = field(default_factory=list)  # (start, end) of each VLQ

    def mark(self, kind: str, offset: int) -> None:
        self.marks.setdefault(kind, []).append(offset)


def scan(raw: bytes) -> Layout:
    """A tolerant scan: stops quietly wherever the file stops making sense."""
    lay = Layout()
    size = len(raw)
    if raw[:4] == b"MThd":
        for offset in (4, 8, 10, 12, 14):
            lay.mark("header", offset)
    pos = 0
    while pos + 8 <= size:
        kind = raw[pos:pos + 4]
        length = int.from_bytes(raw[pos + 4:pos + 8], "big")
        end = min(size, pos + 8 + length)
        lay.chunks.append(Chunk(pos, kind, length, end))
        for name, offset in (("chunk_id", pos), ("chunk_length", pos + 4),
                             ("chunk_body", pos + 8), ("chunk_end", end)):
            lay.mark(name, offset)
        if kind == b"MTrk":
            _scan_track(raw, pos + 8, end, lay)
        pos = pos + 8 + length
    return lay


def _vlq(raw: bytes, pos: int, end: int, lay: Layout) -> tuple[int, int] | None:
    start, value = pos, 0
    while pos < end and pos - start < 4:
        byte = raw[pos]
        pos += 1
        value = value << 7 | (byte & 0x7F)
        if byte < 0x80:
            lay.vlqs.append((start, pos))
            if pos - start > 1:
                lay.mark("vlq_inner", start + 1)
            return value, pos
    return None


def _scan_track(raw: bytes, pos: int, end: int, lay: Layout) -> None:
    status = 0
    while pos < end:
        lay.mark("event", pos)
        got = _vlq(raw, pos, end, lay)
        if got is None or got[1] >= end:
            return
        pos = got[1]
        first = raw[pos]
        if first == 0xFF and pos + 1 < end:
            lay.mark("meta", pos)
            kind = raw[pos + 1]
            lay.mark("meta_length", pos + 2)
            got = _vlq(raw, pos + 2, end, lay)
            if got is None:
                return
            lay.mark("meta_body", got[1])
            if kind == 0x2F:
                lay.mark("end_of_track", pos)
            pos = got[1] + got[0]
            continue
        if first in (0xF0, 0xF7):
            lay.mark("sysex", pos)
            got = _vlq(raw, pos + 1, end, lay)
            if got is None:
                return
            lay.mark("sysex_body", got[1])
            pos = got[1] + got[0]
            continue
        if first >= 0xF0:
            return  # no place in a file: the reader's business, not the scanner's
        if first >= 0x80:
            status = first
            lay.mark("status", pos)
            pos += 1
        elif not status:
            return
        else:
            lay.mark("running_status", pos)
        lay.mark("data", pos)
        pos += 1 if 0xC0 <= status < 0xE0 else 2


# --- mutators ------------------------------------------------------------------

Mutator = Callable[[bytes, Layout, random.Random, bytes], bytes]


def _offset(raw: bytes, lay: Layout, rng: random.Random) -> int:
    """A random offset, at a structural boundary half of the time."""
    if lay.marks and rng.random() < 0.5:
        kind = rng.choice(sorted(lay.marks))
        return min(len(raw), rng.choice(lay.marks[kind]))
    return rng.randrange(len(raw) + 1)


def _fill(rng: random.Random, n: int) -> bytes:
    if rng.random() < 0.5:
        return bytes(rng.randrange(256) for _ in range(n))
    return bytes(rng.choice(INTERESTING) for _ in range(n))


def bit_flip(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    if not raw:
        return _fill(rng, rng.randint(1, 16))
    b = bytearray(raw)
    for _ in range(rng.choice((1, 1, 2, 3, 8))):
        b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    return bytes(b)


def byte_replace(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    if not raw:
        return _fill(rng, rng.randint(1, 16))
    b = bytearray(raw)
    for _ in range(rng.randint(1, 4)):
        i = min(_offset(raw, lay, rng), len(b) - 1)
        b[i] = rng.choice(INTERESTING) if rng.random() < 0.6 else rng.randrange(256)
    return bytes(b)


def insert_run(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    i = _offset(raw, lay, rng)
    return raw[:i] + _fill(rng, rng.choice((1, 2, 3, 4, 8, 64, 500))) + raw[i:]


def delete_run(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    i = _offset(raw, lay, rng)
    return raw[:i] + raw[i + rng.choice((1, 2, 3, 4, 8, 64, 500)):]


def truncate(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    return raw[:max(0, _offset(raw, lay, rng) + rng.choice((-1, 0, 0, 1)))]


def chunk_length(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    if not lay.chunks:
        return truncate(raw, lay, rng, other)
    chunk = rng.choice(lay.chunks)
    true = chunk.end - chunk.start - 8
    lie = rng.choice((*LYING_LENGTHS, true - 1, true + 1, true * 2, max(0, true - 8),
                      rng.randrange(1 << 32)))
    lie = max(0, min(lie, 0xFFFFFFFF))
    at = chunk.start + 4
    return raw[:at] + lie.to_bytes(4, "big") + raw[at + 4:]


def vlq(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    if not lay.vlqs:
        return byte_replace(raw, lay, rng, other)
    start, end = rng.choice(lay.vlqs)
    op = rng.randrange(4)
    if op == 0:     # replace by a bad or extreme number
        new = rng.choice(BAD_VLQS)
    elif op == 1:   # the last byte goes on: the number swallows what follows
        new = raw[start:end - 1] + bytes([raw[end - 1] | 0x80])
    elif op == 2:   # the first byte stops early: the rest is read as an event
        new = bytes([raw[start] & 0x7F]) + raw[start + 1:end]
    else:           # random bytes of the same length
        new = bytes(rng.randrange(256) for _ in range(end - start))
    return raw[:start] + new + raw[end:]


# (offset, width) of MThd length, format, ntracks, division; interesting values of each
_HEADER_FIELDS = ((4, 4, (0, 5, 7, 8, 22, 0xFFFF, 0x7FFFFFFF, 0xFFFFFFFF)),
                  (8, 2, (0, 1, 2, 3, 0x100, 0xFFFF)),
                  (10, 2, (0, 1, 2, 16, 0x7FFF, 0xFFFF)),
                  (12, 2, (0, 1, 2, 24, 0x7FFF, 0x8000, 0x80FF, 0xE250, 0xE728, 0xE300, 0xE700,
                           0xE200, 0xFF01, 0xFFFF)))


def header(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    b = bytearray(raw.ljust(14, b"\0") if raw[:4] == b"MThd" else b"MThd\0\0\0\6" + bytes(6)
                  + raw)
    for _ in range(rng.randint(1, 2)):
        at, width, values = rng.choice(_HEADER_FIELDS)
        value = rng.choice(values) if rng.random() < 0.8 else rng.randrange(1 << (8 * width))
        b[at:at + width] = value.to_bytes(width, "big")
    if rng.random() < 0.2:
        b[:4] = rng.choice((b"MThD", b"MTrk", b"RIFF", b"\0\0\0\0"))
    return bytes(b)


def chunks(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    """Duplicate, drop, shuffle or reverse whole chunks (the header among them)."""
    if len(lay.chunks) < 1:
        return insert_run(raw, lay, rng, other)
    parts = [raw[c.start:c.end] for c in lay.chunks]
    tail = raw[lay.chunks[-1].end:]
    op = rng.randrange(5)
    if op == 0:
        i = rng.randrange(len(parts))
        # many copies of a small chunk; a big one only twice (a case must stay small)
        parts[i:i] = [parts[i]] * rng.choice((1, 1, 2, 50 if len(parts[i]) < 2000 else 2))
    elif op == 1 and len(parts) > 1:
        del parts[rng.randrange(len(parts))]
    elif op == 2:
        head, rest = parts[:1], parts[1:]
        rng.shuffle(rest)
        parts = head + rest
    elif op == 3:
        rng.shuffle(parts)  # the header may move, too
    else:
        parts.reverse()
    return b"".join(parts) + tail


def splice(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    """Two files in one: a head of this one and a tail of the other, or the other's
    tracks under this header, or one of its tracks inserted among these."""
    olay = scan(other)
    op = rng.randrange(3)
    if op == 0 or not olay.chunks or not lay.chunks:
        return raw[:_offset(raw, lay, rng)] + other[_offset(other, olay, rng):]
    tracks = [other[c.start:c.end] for c in olay.chunks if c.kind == b"MTrk"] or [other]
    if op == 1:
        return raw[:lay.chunks[0].end] + b"".join(tracks)
    at = rng.choice(lay.chunks).end
    return raw[:at] + rng.choice(tracks) + raw[at:]


def havoc(raw: bytes, lay: Layout, rng: random.Random, other: bytes) -> bytes:
    """Two to five mutations in a row, the layout rescanned between them."""
    for _ in range(rng.randint(2, 5)):
        op = rng.choice(_SINGLE)
        raw = op(raw, lay, rng, other)
        lay = scan(raw)
    return raw


_SINGLE: tuple[Mutator, ...] = (bit_flip, byte_replace, insert_run, delete_run, truncate,
                                chunk_length, vlq, header, chunks, splice)
MUTATORS: dict[str, Mutator] = {op.__name__: op for op in (*_SINGLE, havoc)}


def truncations(raw: bytes, lay: Layout, rng: random.Random, per_kind: int
                ) -> Iterator[tuple[str, int]]:
    """(kind, length) to cut the file to: just before, at and just after up to
    ``per_kind`` boundaries of every kind, each length once."""
    seen: set[int] = set()
    for kind in sorted(lay.marks):
        offsets = sorted(set(lay.marks[kind]))
        for offset in rng.sample(offsets, min(per_kind, len(offsets))):
            for cut in (offset - 1, offset, offset + 1):
                if 0 <= cut < len(raw) and cut not in seen:
                    seen.add(cut)
                    yield kind, cut


# --- a watchdog ----------------------------------------------------------------

class CaseTimeout(BaseException):
    """Raised by ``deadline``; a BaseException so no ``except Exception`` swallows it."""


@contextmanager
def deadline(seconds: float, what: str) -> Iterator[None]:
    """Fail with ``what`` if the block runs longer than ``seconds`` (main thread only):
    a hang becomes a failing test that names its case instead of a stuck CI run.
    An outer SIGALRM timer (pytest-timeout's) is put back with the time it had left."""
    def expire(signum, frame):
        raise CaseTimeout(f"{what}: still running after {seconds} s (or the test's timeout)")

    outer, interval = signal.getitimer(signal.ITIMER_REAL)
    previous = signal.signal(signal.SIGALRM, expire)
    start = time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, min(seconds, outer) if outer else seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer:
            left = outer - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3), interval)


# --- MIDI byte streams as a port delivers them ----------------------------------------

_DATA_LENGTH = {0x80: 2, 0x90: 2, 0xA0: 2, 0xB0: 2, 0xC0: 1, 0xD0: 1, 0xE0: 2}
_SYSTEM_LENGTH = {0xF1: 1, 0xF2: 2, 0xF3: 1, 0xF6: 0}


def frame_like_a_port(data: bytes) -> Iterator[mido.Message]:
    """Complete messages from a byte stream the way a driver frames them for
    python-rtmidi (running status applied, real-time bytes delivered on their
    own, sysex up to F7), each built as mido's rtmidi backend builds it:
    ``Message.from_bytes``, anything that raises ValueError dropped."""
    status, pending = 0, []
    sysex: list[int] | None = None
    for byte in data:
        if byte >= 0xF8:                       # real-time: may sit inside anything
            yield from _built([byte])
            continue
        if sysex is not None:
            if byte < 0x80:
                sysex.append(byte)
                continue
            if byte == 0xF7:
                yield from _built(sysex + [0xF7])
                sysex = None
                continue
            sysex = None                           # a status byte ends an unterminated sysex
        if byte == 0xF0:
            sysex, status, pending = [0xF0], 0, []
        elif byte >= 0xF0:                         # system common cancels running status
            status, pending = byte, []
            if _SYSTEM_LENGTH.get(byte) == 0 or byte not in _SYSTEM_LENGTH:
                yield from _built([byte])          # tune request, or undefined: the backend decides
                status = 0
        elif byte >= 0x80:
            status, pending = byte, []
        elif status:
            pending.append(byte)
            need = _DATA_LENGTH.get(status & 0xF0, _SYSTEM_LENGTH.get(status, 0))
            if len(pending) == need:
                yield from _built([status, *pending])
                pending = []
                if status >= 0xF0:
                    status = 0                     # no running status for system common


def _built(data: list[int]) -> Iterator[mido.Message]:
    try:
        yield mido.Message.from_bytes(data)
    except ValueError:
        return
