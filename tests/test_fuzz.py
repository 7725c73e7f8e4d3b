"""Fuzzing (docs/DESIGN.md §8, docs/FAULTS.md): the MIDI file reader on mutated bytes of every
file in tests/data/midi, the live note model on random message streams, and
the OSC control parser on random and mutated datagrams.

Every case is seeded (its id carries what is needed to rebuild it), every run
makes the same cases, and each case runs under a watchdog so that a hang fails
with the case's name instead of stalling CI. Each test prints a summary (case
counts per class, the slowest case, memory peaks); ``pytest -s`` shows it.
"""
from __future__ import annotations

import gc
import json
import math
import random
import re
import subprocess
import sys
import time
import tracemalloc
from bisect import bisect_right
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cache
from itertools import pairwise
from pathlib import Path

import mido
import pytest
from pythonosc.osc_message_builder import OscMessageBuilder

from live.config.loader import load_config
from live.config.sections import MidiSection
from live.errors import MidiFileError
from live.midi.lead import followed_notes
from live.midi.notes import MAX_DURATION, MAX_INTENSITY, Note, NoteTracker
from live.midi.smf import read_midi_bytes
from live.midi.song import ChannelPick, notes_from_midi, pick_channels
from live.runtime.control_server import MAX_PACKET, parse_request
from live.segmentation.dp import Segment, segment_notes
from live.segmentation.objective import SegmentParams
from live.segmentation.online import OnlineSegmenter
from tests.support.fuzzing import (
    MUTATORS,
    CaseTimeout,
    deadline,
    frame_like_a_port,
    scan,
    truncations,
)

DATA = Path(__file__).parent / "data" / "midi"
FILES = sorted(DATA.rglob("*.mid"))
CONFIG = load_config(None)
PARAMS = SegmentParams.from_config(CONFIG)

CASE_BUDGET_S = 5.0      # a guard against pathological reads (seconds, not a benchmark: machines are shared)
HANG_S = 10.0            # the watchdog: past this a case is a hang, not slowness
SEED = 0x5EED_F11E


# --- shared checks -----------------------------------------------------------------

def check_notes(notes: Sequence[Note], where: str) -> None:
    """docs/DESIGN.md §1 on every note: durations in [0, 64] sixteenths, intensities in
    [0, 120], MIDI pitches (None for rests), finite non-decreasing onsets."""
    last = -math.inf
    for i, n in enumerate(notes):
        at = f"{where}: note {i} {n}"
        assert isinstance(n, Note), at
        assert math.isfinite(n.onset_s) and n.onset_s >= last, at
        assert math.isfinite(n.duration) and 0.0 <= n.duration <= MAX_DURATION, at
        assert type(n.intensity) is int and 0 <= n.intensity <= MAX_INTENSITY, at
        assert math.isfinite(n.sixteenth_s) and n.sixteenth_s > 0, at
        if n.is_rest:
            assert n.pitch is None and n.intensity == 0 and not n.is_beat, at
        else:
            assert type(n.pitch) is int and 0 <= n.pitch <= 127, at
        last = n.onset_s


def check_segments(segments: Sequence[Segment], n: int, where: str) -> None:
    """Segments tile the notes 0..n without gaps, each with a finite cost."""
    assert (segments[0].start, segments[-1].end) == (0, n) if n else not segments, where
    for a, b in pairwise(segments):
        assert a.end == b.start, where
    assert all(s.end > s.start and math.isfinite(s.cost) and s.cost >= 0 for s in segments), where


def check_refusal(err: MidiFileError, name: str) -> None:
    """The one-line answer of docs/DESIGN.md §8, and never the reader's safety net (which
    would mean an unexpected exception was caught and relabelled)."""
    text = str(err)
    assert text.startswith(f"{name}: ") and err.path == name, text
    assert "\n" not in text and "\r" not in text, text
    assert "reader error" not in text, text


# --- 1. the MIDI file reader on mutated files --------------------------------------

@dataclass(frozen=True, slots=True)
class FileCase:
    id: str          # file:class:detail (the detail is the seed or the cut)
    kind: str        # mutation class
    data: bytes


def _reps(size: int) -> int:
    """Cases per mutation class for a file of ``size`` bytes: every file gets its
    share, the few big ones fewer (a case of the 65 KB file costs ~40 small ones)."""
    for limit, reps in ((1000, 20), (3000, 16), (8000, 6), (20000, 2)):
        if size <= limit:
            return reps
    return 1


@cache
def file_cases() -> tuple[FileCase, ...]:
    """The same cases on every run (made once per session: the CLI test samples
    them too): truncations at every kind of boundary, then ``_reps`` cases of
    each mutation class, per file."""
    return tuple(_file_cases())


def _file_cases() -> Iterator[FileCase]:
    rng = random.Random(SEED)
    raws = [p.read_bytes() for p in FILES]
    # splice donors: every file but the big ones, which would make every splice a big case
    donors = [raw for raw in raws if len(raw) <= 20000]
    for path, raw in zip(FILES, raws, strict=True):
        name = path.relative_to(DATA).as_posix()
        lay = scan(raw)
        per_kind = 3 if len(raw) <= 1000 else 2 if len(raw) <= 3000 else 1
        for kind, cut in truncations(raw, lay, rng, per_kind):
            yield FileCase(f"{name}:truncate_at_{kind}:{cut}", "truncate_at_boundary", raw[:cut])
        for op_name, op in MUTATORS.items():
            for _ in range(_reps(len(raw))):
                seed = rng.randrange(1 << 32)
                case_rng = random.Random(seed)
                other = case_rng.choice(donors)
                yield FileCase(f"{name}:{op_name}:{seed}", op_name, op(raw, lay, case_rng, other))


CAUSES: Counter = Counter()  # refusal messages with numbers and names blanked


def _cause(err: MidiFileError) -> str:
    return re.sub(r"b'.*?'|0x[0-9A-F]+|\d+", "#", err.cause)


def full_path(raw: bytes, name: str) -> tuple[str, list[Note]]:
    """What ``live-motion segment`` does with the bytes: read, pick, notes, segments.
    Returns the outcome and the notes; raises only on a broken promise."""
    try:
        data = read_midi_bytes(raw, name)
    except MidiFileError as err:
        check_refusal(err, name)
        CAUSES[_cause(err)] += 1
        return "refused", []
    assert data.events and data.ticks_per_beat > 0 and math.isfinite(data.duration_s), name
    assert all(a.tick <= b.tick and a.time_s <= b.time_s
               for a, b in pairwise(data.events)), name
    try:
        pick = pick_channels(data)
        notes = notes_from_midi(data, pick, CONFIG)
        if notes:   # where the melody rests long, another part leads (live.midi.song.load_song)
            notes, _ = followed_notes(
                notes, data.duration_s, data, pick.melody, MidiSection.from_config(CONFIG).follow_gap_s,
                lambda ch: notes_from_midi(data, ChannelPick(ch, pick.rhythm), CONFIG))
    except MidiFileError as err:
        check_refusal(err, name)
        CAUSES[_cause(err)] += 1
        return "no_notes", []
    check_notes(notes, name)
    if not notes:  # load_song's answer: a file whose melody has no notes is refused
        return "no_notes", []
    segments = segment_notes(notes, PARAMS.for_notes(notes))
    check_segments(segments, len(notes), name)
    return "loaded", notes


def traced_peak(fn, *args) -> int:
    """Peak bytes ``fn(*args)`` held at once, by tracemalloc (MidiFileError allowed)."""
    tracemalloc.start()
    try:
        fn(*args)
    except MidiFileError:
        pass
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def run_file_case(case: FileCase, trace: str | None) -> tuple[str, float, int]:
    """(outcome, seconds, traced peak bytes or 0) of one case; any exception other
    than MidiFileError fails the test with the case id. ``trace``: None, "reader"
    (the reader's peak, in a run of its own) or "all" (the whole path traced)."""
    name = f"fuzz/{case.id.replace(':', '_')}.mid"
    peak = 0
    try:
        with deadline(HANG_S, case.id):
            if trace == "reader":
                peak = traced_peak(read_midi_bytes, case.data, name)
            if trace == "all":
                tracemalloc.start()
            start = time.perf_counter()
            outcome, _ = full_path(case.data, name)
            elapsed = time.perf_counter() - start
            if trace == "all":
                peak = tracemalloc.get_traced_memory()[1]
    except (AssertionError, CaseTimeout):
        raise
    except Exception as err:  # noqa: BLE001 - any escape is the bug we are looking for
        raise AssertionError(f"{case.id}: {type(err).__name__} escaped: {err}") from err
    finally:
        if tracemalloc.is_tracing():
            tracemalloc.stop()
    return outcome, elapsed, peak


# tracemalloc makes allocation ~4x dearer, so the whole path is traced in one
# case of 40, and the reader alone in every case whose lengths lie (the cases
# that could make it allocate what is not there)
TRACE_EVERY = 40
TRACE_READER = {"chunk_length", "header"}
TRACED_SLOWDOWN = 4      # ... and such a case gets that much more time
PEAK_CAP = 64 << 20      # no case may hold more than this at once ...
PEAK_PER_BYTE = 2000     # ... nor more than this many times its size plus 4 MB


@pytest.mark.slow
def test_mutated_files_load_or_refuse_with_one_line():
    cases = file_cases()
    CAUSES.clear()
    outcomes: Counter = Counter()
    by_class: Counter = Counter()
    slowest = (0.0, "")
    peak_max = (0, "")
    traced_cases = 0
    for i, case in enumerate(cases):
        trace = "all" if i % TRACE_EVERY == 0 else "reader" if case.kind in TRACE_READER else None
        traced = trace == "all"
        outcome, elapsed, peak = run_file_case(case, trace)
        outcomes[outcome] += 1
        by_class[case.kind] += 1
        traced_cases += trace is not None
        budget = CASE_BUDGET_S * (TRACED_SLOWDOWN if traced else 1)
        assert elapsed < budget, f"{case.id}: {elapsed:.2f} s (traced: {traced})"
        if not traced:
            slowest = max(slowest, (elapsed, case.id))
        assert peak < min(PEAK_CAP, PEAK_PER_BYTE * len(case.data) + (4 << 20)), \
            f"{case.id}: peak {peak} bytes for {len(case.data)}"
        peak_max = max(peak_max, (peak, case.id))
    print(f"\nfile cases: {len(cases)} over {len(FILES)} files; outcomes {dict(outcomes)}")
    print(f"per class: {dict(sorted(by_class.items()))}")
    print(f"{len(CAUSES)} distinct refusals, most common: {CAUSES.most_common(6)}")
    print(f"slowest: {slowest[0] * 1e3:.1f} ms ({slowest[1]}); "
          f"largest traced peak of {traced_cases} traced: {peak_max[0] / 2**20:.2f} MB "
          f"({peak_max[1]})")
    assert len(cases) >= 10_000
    assert all(by_class[k] >= 50 for k in MUTATORS) and by_class["truncate_at_boundary"] >= 500
    # a fuzzer whose cases all fail at the header would prove little
    assert outcomes["loaded"] >= 0.3 * len(cases) and outcomes["refused"] >= 0.1 * len(cases)
    assert len(CAUSES) >= 15  # ... or all at one check of the reader


def _with_delay(raw: bytes, delta: bytes) -> bytes:
    """``raw`` with an empty text event ``delta`` ticks long first in its first track."""
    at = raw.index(b"MTrk")
    length = int.from_bytes(raw[at + 4:at + 8], "big") + len(delta) + 3
    return raw[:at + 4] + length.to_bytes(4, "big") + delta + b"\xff\x01\x00" + raw[at + 8:]


@pytest.mark.parametrize("delta", [b"\x84\x80\x80\x00", b"\xff\xff\xff\x7f"],
                         ids=["2.4_hours", "max_delta_78_hours"])
def test_grid_beats_of_an_absurdly_long_file_are_refused_fast(delta):
    """Found by the fuzzer: a single-part file takes its beats from the metre,
    i.e. from MIDI clock at 24 per quarter note over the whole file, and one
    corrupt delta time (a flipped byte in a VLQ) made a 2 KB reel ask for half a
    million clock messages (seconds), or with the largest delta 13 million.
    Now refused at once, with one line."""
    raw = _with_delay((DATA / "permissive/folk_reel_sally_gardens_cre.mid").read_bytes(), delta)
    data = read_midi_bytes(raw, "long.mid")
    assert pick_channels(data).rhythm is None and data.duration_s > 2 * 3600
    start = time.perf_counter()
    with pytest.raises(MidiFileError, match="too long to take beats from the metre") as info:
        notes_from_midi(data, pick_channels(data), CONFIG)
    assert time.perf_counter() - start < 0.05
    check_refusal(info.value, "long.mid")
    # the same delay in a file with a rhythm channel costs nothing and still loads
    other = _with_delay((DATA / "permissive/drums_rock_135bpm_gmd.mid").read_bytes(), delta)
    assert full_path(other, "drums.mid")[0] == "loaded"


CLI_CASES = 30


@pytest.mark.slow
def test_cli_on_mutated_files(tmp_path):
    """``python -m live segment FILE --json`` as a user runs it: exit 0 and a JSON
    document whose notes match the in-process path, or exit 2 and one line on
    stderr naming the file, never a traceback."""
    rng = random.Random(SEED + 1)
    cases = rng.sample(file_cases(), CLI_CASES)
    codes: Counter = Counter()
    for i, case in enumerate(cases):
        path = tmp_path / f"case{i:02d}_{case.kind}.mid"
        path.write_bytes(case.data)
        expected, notes = full_path(case.data, str(path))
        proc = subprocess.run([sys.executable, "-m", "live", "segment", str(path), "--json"],
                              capture_output=True, text=True, timeout=60)
        codes[proc.returncode] += 1
        assert "Traceback" not in proc.stderr, (case.id, proc.stderr)
        if expected == "loaded":
            assert proc.returncode == 0, (case.id, proc.stderr)
            doc = json.loads(proc.stdout)
            assert doc["segments"][-1]["end"] == len(doc["notes"]) == len(notes), case.id
            assert [n["pitch"] for n in doc["notes"]] == [n.pitch for n in notes], case.id
            for n in doc["notes"]:
                assert 0 <= n["duration"] <= MAX_DURATION and 0 <= n["intensity"] <= MAX_INTENSITY
                assert (n["pitch"] is None) == n["is_rest"], case.id
        else:
            assert proc.returncode == 2 and proc.stdout == "", (case.id, proc.returncode)
            lines = proc.stderr.splitlines()
            assert len(lines) == 1 and str(path) in lines[0], (case.id, proc.stderr)
    print(f"\nCLI cases: {CLI_CASES}, exit codes {dict(codes)}")
    assert codes[0] >= 5 and codes[2] >= 5  # both answers were exercised


# --- 2. the live note model on random message streams --------------------------------

MELODY, RHYTHM = 0, 9
FRAME_S = 1 / 60          # the daemon advances the tracker once a frame


def _note_on(rng: random.Random, channel: int) -> list[int]:
    velocity = rng.choice((0, 1, 64, 100, 127, rng.randrange(128)))  # 0 is a note_off
    return [0x90 | channel, rng.randrange(128), velocity]


def _other_channel(rng: random.Random) -> int:
    return rng.choice([c for c in range(16) if c not in (MELODY, RHYTHM)])


# Phrases of raw bytes a port or a cable might carry; each returns a list of ints.
PHRASES = {
    "melody_on": lambda r: _note_on(r, MELODY),
    "melody_off": lambda r: [0x80 | MELODY, r.randrange(128), r.randrange(128)],
    "rhythm_on": lambda r: _note_on(r, RHYTHM),
    "other_on": lambda r: _note_on(r, _other_channel(r)),
    "running_status": lambda r: [x for _ in range(r.randint(1, 8))
                                 for x in (r.randrange(128), r.randrange(128))],
    "stray_data": lambda r: [r.randrange(128) for _ in range(r.randint(1, 5))],
    "truncated": lambda r: [r.choice((0x80, 0x90, 0xA0, 0xB0, 0xE0)) | r.randrange(16),
                            r.randrange(128)],
    "sysex": lambda r: [0xF0, *(r.randrange(128) for _ in range(r.randint(0, 40))), 0xF7],
    "sysex_unterminated": lambda r: [0xF0, *(r.randrange(128) for _ in range(r.randint(0, 40)))],
    "undefined": lambda r: [r.choice((0xF4, 0xF5, 0xFD, 0xF9))],
    "clock": lambda r: [0xF8] * r.randint(1, 48),
    "transport": lambda r: [x for _ in range(r.randint(1, 6)) for x in r.choice(
        ([0xFA], [0xFB], [0xFC], [0xF2, r.randrange(128), r.randrange(128)]))],
    "system_common": lambda r: r.choice(([0xF1, r.randrange(128)], [0xF3, r.randrange(128)],
                                         [0xF6], [0xFE], [0xFF])),
    "voice": lambda r: r.choice((
        [0xA0 | r.randrange(16), r.randrange(128), r.randrange(128)],      # polytouch
        [0xB0 | r.randrange(16), r.randrange(128), r.randrange(128)],      # control change
        [0xC0 | r.randrange(16), r.randrange(128)],                        # program change
        [0xD0 | r.randrange(16), r.randrange(128)],                        # aftertouch
        [0xE0 | r.randrange(16), *r.choice(((0, 0), (127, 127), (0, 64)))])),  # pitchwheel
    "melody_flood": lambda r: [x for _ in range(r.randint(20, 150)) for x in _note_on(r, MELODY)],
    "other_flood": lambda r: [x for _ in range(r.randint(20, 150))
                              for x in _note_on(r, _other_channel(r))],
    "random_bytes": lambda r: [r.randrange(256) for _ in range(r.randint(1, 32))],
}
PHRASE_NAMES = sorted(PHRASES)

# Time between two messages: simultaneous, a flood, playing, pauses, absurd gaps.
GAPS = (lambda r: 0.0, lambda r: r.uniform(0, 0.001), lambda r: r.expovariate(8.0),
        lambda r: r.uniform(1, 30), lambda r: r.choice((1e3, 1e6, 3e7)))
GAP_WEIGHTS = (20, 30, 45, 4, 1)


def random_stream(rng: random.Random, phrases: int) -> bytes:
    return bytes(x for _ in range(phrases) for x in PHRASES[rng.choice(PHRASE_NAMES)](rng))


def parsed(data: bytes, rng: random.Random) -> list[mido.Message]:
    """Messages as the daemon gets them: mido's parser on the byte stream, or
    (every other stream) framed like a driver with running status applied."""
    if rng.random() < 0.5:
        parser = mido.Parser()
        parser.feed(data)
        return list(parser)
    return list(frame_like_a_port(data))


@dataclass(slots=True)
class Drive:
    """What one driven stream produced, and the bound its segmenter window had to keep."""

    notes: list[Note]
    segments: list[Segment]
    window_bound: int = 0   # most notes pushed since the render clock's last force


def drive(tracker: NoteTracker, segmenter: OnlineSegmenter | None,
          messages: Sequence[mido.Message | mido.MetaMessage], rng: random.Random,
          lookahead_s: float) -> Drive:
    """Feed the messages stamped with non-decreasing random times, advance at
    random points (also inside long gaps), push each final note into the
    segmenter and force it with a render clock ``lookahead_s`` behind: with
    ``force``, or (every other stream) one ``commit_first`` at a time with the
    tracker's ``idle`` as the daemon's performer does."""
    out = Drive([], [])
    daemon_style = rng.random() < 0.5
    onsets: list[float] = []
    until = -math.inf

    def push(found: list[Note]) -> None:
        # the window may hold the notes after the render clock's last force, and
        # those that just arrived: no more, however long the stream
        after = len(onsets) - bisect_right(onsets, until)
        out.window_bound = max(out.window_bound, after + len(found))
        for note in found:
            out.segments.extend(segmenter.push(note))
            onsets.append(note.onset_s)

    def take(now: float) -> None:
        nonlocal until
        found = tracker.advance(now)
        out.notes.extend(found)
        if segmenter is None:
            return
        push(found)
        until = max(until, now - lookahead_s)
        if daemon_style:
            while segmenter.pending and segmenter.pending[0].onset_s <= until:
                out.segments.append(segmenter.commit_first(at_rest=tracker.idle))
        else:
            out.segments.extend(segmenter.force(until))
        assert all(n.onset_s > until for n in segmenter.pending)

    t = rng.uniform(0, 1e4)
    for msg in messages:
        gap = rng.choices(GAPS, GAP_WEIGHTS)[0](rng)
        if gap > 0.5:  # a long gap: the daemon's frames went on advancing meanwhile
            for now in sorted(rng.uniform(t, t + gap) for _ in range(rng.randint(0, 3))):
                take(now)
        t += gap
        tracker.feed(t, msg)
        if rng.random() < 0.3:
            take(t)
    end = t + rng.choice((0.0, 0.01, 5.0))
    found = tracker.flush(end)
    out.notes.extend(found)
    if segmenter is not None:
        push(found)
        out.segments.extend(segmenter.flush())
    return out


def max_in_window(onsets: Sequence[float], span: float) -> int:
    """Most onsets in any half-open window of length ``span``."""
    best, lo = 0, 0
    for hi, t in enumerate(onsets):
        while onsets[lo] <= t - span:
            lo += 1
        best = max(best, hi - lo + 1)
    return best


STREAMS = 120


def test_random_streams_keep_the_note_model_well_formed():
    rng = random.Random(SEED + 2)
    lookahead = CONFIG["live"]["lookahead_s"]
    totals: Counter = Counter()
    slowest = (0.0, -1)
    for k in range(STREAMS):
        data = random_stream(rng, rng.randint(20, 250))
        messages = parsed(data, rng)
        tracker = NoteTracker(melody=MELODY, rhythm=rng.choice((RHYTHM, None)))
        segmenter = OnlineSegmenter(PARAMS)  # rho_ref "auto": a running estimate, as live
        start = time.perf_counter()
        with deadline(HANG_S, f"stream {k}"):
            run = drive(tracker, segmenter, messages, rng, lookahead)
        elapsed = time.perf_counter() - start
        assert elapsed < CASE_BUDGET_S, (k, elapsed)
        slowest = max(slowest, (elapsed, k))
        notes, segments = run.notes, run.segments
        check_notes(notes, f"stream {k}")
        check_segments(segments, len(notes), f"stream {k}")
        assert [n for s in segments for n in s.notes] == notes, k
        assert segmenter.stats.window_max <= run.window_bound, (k, run.window_bound)
        assert not tracker._closed and len(tracker._rhythm_onsets) <= 4096, k
        totals["bytes"] += len(data)
        totals["messages"] += len(messages)
        totals["notes"] += len(notes)
        totals["segments"] += len(segments)
        totals["window_max"] = max(totals["window_max"], segmenter.stats.window_max)
        totals["stuck_closed"] += tracker.stats.stuck_closed
        totals["chord_merged"] += tracker.stats.chord_merged
        totals["ignored"] += tracker.stats.ignored
    print(f"\nstreams: {STREAMS}, {dict(totals)}; slowest {slowest[0] * 1e3:.1f} ms "
          f"(stream {slowest[1]})")
    assert totals["messages"] > 20_000 and totals["notes"] > 2_000


def _flood(rng: random.Random, count: int, rate_hz: float, channel: int
           ) -> Iterator[tuple[float, mido.Message]]:
    """``count`` note_ons without a note_off at ``rate_hz``. A pool of 1000 is
    parsed from bytes with mido's parser and cycled: the stream is never held
    whole, and the parser's cost (tested on random streams above) stays out."""
    parser = mido.Parser()
    parser.feed(bytes(x for _ in range(1000)
                      for x in (0x90 | channel, rng.randrange(40, 100), rng.randint(1, 127))))
    pool = list(parser)
    for i in range(count):
        yield (i + 1) / rate_hz, pool[i % len(pool)]


@pytest.mark.slow
@pytest.mark.parametrize("channel, rate_hz", [(MELODY, 5000.0), (MELODY, 48.0),
                                              (RHYTHM, 5000.0)],
                         ids=["melody_5kHz", "melody_48Hz_each_a_note", "rhythm_5kHz"])
def test_flood_of_note_ons_keeps_state_and_memory_bounded(channel, rate_hz):
    """100k note_ons and never a note_off, advanced once a frame as the daemon
    does: the tracker's queues stay small and its memory does not grow with the
    length of the stream (the same after 100k messages as after 10k)."""
    rng = random.Random(SEED + 3)
    tracker = NoteTracker(melody=MELODY, rhythm=RHYTHM)
    next_frame = FRAME_S
    largest: Counter = Counter()
    emitted = 0
    last_onset = -math.inf
    sizes = {}
    gc.collect()
    tracemalloc.start()
    try:
        for i, (t, msg) in enumerate(_flood(rng, 100_000, rate_hz, channel), start=1):
            tracker.feed(t, msg)
            while next_frame <= t:
                for note in tracker.advance(next_frame):
                    # checked and dropped here, so that only the model's own state stays
                    assert note.onset_s >= last_onset and 0 <= note.duration <= MAX_DURATION
                    last_onset = note.onset_s
                    emitted += 1
                next_frame += FRAME_S
            largest["closed"] = max(largest["closed"], len(tracker._closed))
            largest["rhythm"] = max(largest["rhythm"], len(tracker._rhythm_onsets))
            if i in (10_000, 100_000):
                gc.collect()
                sizes[i] = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    growth = sizes[100_000] - sizes[10_000]
    print(f"\nflood ch{channel + 1} {rate_hz:g}/s: {emitted} notes, largest _closed "
          f"{largest['closed']}, _rhythm_onsets {largest['rhythm']}; traced "
          f"{sizes[10_000] / 1024:.1f} KB after 10k, {sizes[100_000] / 1024:.1f} KB after 100k")
    # a note waits in _closed for its beat window only (40 ms: a few frames' worth)
    assert largest["closed"] <= 4 and largest["rhythm"] <= 4096
    assert growth < 16 * 1024, growth
    if channel == MELODY:
        assert emitted > 900 and tracker.stats.chord_merged + emitted >= 99_000


def test_flood_of_melody_notes_keeps_the_segmenter_window_bounded():
    """A note flood the chord window cannot merge (40 distinct notes a second),
    final notes pushed into the segmenter and ``force`` called every frame with
    the render clock a look-ahead behind: the window never holds more than the
    notes of one look-ahead and a frame."""
    rng = random.Random(SEED + 6)
    tracker = NoteTracker(melody=MELODY, rhythm=RHYTHM)
    segmenter = OnlineSegmenter(PARAMS)
    lookahead = CONFIG["live"]["lookahead_s"]
    onsets: list[float] = []
    segments: list[Segment] = []
    next_frame = FRAME_S
    for t, msg in _flood(rng, 5000, 40.0, MELODY):
        tracker.feed(t, msg)
        while next_frame <= t:
            for note in tracker.advance(next_frame):
                onsets.append(note.onset_s)
                segments += segmenter.push(note)
            segments += segmenter.force(next_frame - lookahead)
            next_frame += FRAME_S
    segments += segmenter.force(next_frame - lookahead) + segmenter.flush()
    check_segments(segments, len(onsets), "melody flood")
    bound = max_in_window(onsets, lookahead + FRAME_S) + 1
    print(f"\nsegmenter under a 40/s melody flood: window max {segmenter.stats.window_max} "
          f"(bound {bound}), {segmenter.stats}")
    assert len(onsets) > 4900 and segmenter.stats.window_max <= bound <= 200


# Messages mido can build that a port rarely sends, and the meta messages the
# file path feeds the same tracker: none may raise, each is counted.
ODD_MESSAGES = [
    mido.Message("sysex", data=()), mido.Message("sysex", data=[0x7F] * 4000),
    mido.Message("quarter_frame", frame_type=7, frame_value=15),
    mido.Message("polytouch", channel=MELODY, note=127, value=127),
    mido.Message("aftertouch", channel=MELODY, value=0),
    mido.Message("pitchwheel", channel=MELODY, pitch=-8192),
    mido.Message("pitchwheel", channel=MELODY, pitch=8191),
    mido.Message("program_change", channel=MELODY, program=127),
    mido.Message("control_change", channel=MELODY, control=123, value=0),  # all notes off
    mido.Message("songpos", pos=16383), mido.Message("songpos", pos=0),
    mido.Message("song_select", song=127), mido.Message("tune_request"),
    mido.Message("reset"), mido.Message("active_sensing"),
    mido.Message("start"), mido.Message("stop"), mido.Message("continue"),
    mido.Message("note_on", channel=MELODY, note=0, velocity=127),
    mido.Message("note_on", channel=MELODY, note=127, velocity=0),
    mido.Message("note_off", channel=MELODY, note=127, velocity=127),
    mido.MetaMessage("set_tempo", tempo=0), mido.MetaMessage("set_tempo", tempo=1),
    mido.MetaMessage("set_tempo", tempo=0xFFFFFF),
    mido.MetaMessage("time_signature", numerator=255, denominator=2 ** 255),
    mido.MetaMessage("time_signature", numerator=0, denominator=1),
    mido.MetaMessage("time_signature", numerator=6, denominator=8),
    mido.MetaMessage("key_signature", key="C#m"), mido.MetaMessage("end_of_track"),
    mido.MetaMessage("text", text="\x00\xff" * 100), mido.MetaMessage("lyrics", text=""),
    mido.MetaMessage("track_name", name="x"), mido.MetaMessage("marker", text="m"),
    mido.MetaMessage("smpte_offset", frame_rate=29.97, hours=23),
    mido.MetaMessage("sequencer_specific", data=(1, 2, 3)),
    mido.MetaMessage("channel_prefix", channel=15), mido.MetaMessage("midi_port", port=255),
    mido.MetaMessage("sequence_number", number=65535),
    mido.MetaMessage("copyright", text="c"), mido.MetaMessage("instrument_name", name="i"),
    mido.MetaMessage("cue_marker", text="q"), mido.MetaMessage("device_name", name="d"),
]


def test_odd_messages_and_meta_messages_are_taken_quietly():
    rng = random.Random(SEED + 4)
    for rhythm in (RHYTHM, None):
        for _ in range(20):
            messages = [rng.choice(ODD_MESSAGES) for _ in range(300)]
            messages += [mido.Message("note_on", channel=MELODY, note=rng.randrange(128),
                                      velocity=rng.randrange(128)) for _ in range(100)]
            rng.shuffle(messages)
            tracker = NoteTracker(melody=MELODY, rhythm=rhythm)
            run = drive(tracker, OnlineSegmenter(PARAMS), messages, rng, 4.0)
            check_notes(run.notes, "odd messages")
            check_segments(run.segments, len(run.notes), "odd messages")
            assert 20.0 <= tracker.tempo_bpm <= 400.0
            assert tracker.stats.messages == len(messages)


def test_time_going_backwards_is_survived():
    """The tracker asks for non-decreasing time; if a caller breaks that (two
    sources merged, a clock stepped back) it must still not raise, and what it
    hands over stays in range."""
    rng = random.Random(SEED + 5)
    for k in range(30):
        messages = parsed(random_stream(rng, 200), rng)
        tracker = NoteTracker(melody=MELODY, rhythm=rng.choice((RHYTHM, None)))
        t, out = 100.0, []
        for msg in messages:
            t = max(0.0, t + rng.uniform(-0.5, 0.5))
            tracker.feed(t, msg)
            if rng.random() < 0.3:
                out += tracker.advance(t + rng.uniform(-1, 1))
        out += tracker.flush(t - 1.0)
        for n in out:
            assert 0 <= n.duration <= MAX_DURATION and 0 <= n.intensity <= MAX_INTENSITY, k
            assert (n.pitch is None) == n.is_rest and math.isfinite(n.onset_s), k


# --- 3. the OSC control parser on random and mutated datagrams --------------------------

PROBLEM_KINDS = {"oversized", "malformed", "type", "address"}
NAMES = ("w1", "motion.l1", "l1", "segment.max_notes", "..", "a..b", "../../etc/passwd",
         "x/y", "", "é", "a b", "a\x01", "motion.", ".hidden", "w1;rm", "__import__", "1x")
VALUES = (0, 1, -1, 2**31 - 1, -2**31, 2**62, 0.5, -0.0, float("nan"), float("inf"),
          "jazz", "", "../x", b"\x00\xff", True, False, None, [1, 2], [[]])


def valid_message(rng: random.Random) -> bytes:
    kind = rng.random()
    address = (f"/live/param/{rng.choice(NAMES)}" if kind < 0.6 else
               "/live/preset" if kind < 0.9 else rng.choice(("/live", "/other", "/live/param")))
    builder = OscMessageBuilder(address)
    for _ in range(rng.choice((1, 1, 1, 0, 2, 5))):
        value = rng.choice(VALUES)
        if isinstance(value, float) and rng.random() < 0.5:
            builder.add_arg(value, OscMessageBuilder.ARG_TYPE_DOUBLE)
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 2**31:
            builder.add_arg(value, OscMessageBuilder.ARG_TYPE_INT64)
        else:
            builder.add_arg(value)
    return builder.build().dgram


def bundle(*contents: bytes) -> bytes:
    """An OSC bundle, time tag "immediately", of the given element datagrams."""
    return b"#bundle\0" + (1).to_bytes(8, "big") + b"".join(
        len(c).to_bytes(4, "big") + c for c in contents)


def valid_bundle(rng: random.Random, depth: int) -> bytes:
    return bundle(*(valid_bundle(rng, depth - 1) if depth and rng.random() < 0.4
                    else valid_message(rng) for _ in range(rng.randint(1, 3))))


def _tags_at(d: bytes) -> int:
    """Offset of a message's type tag string (after the padded address), or -1."""
    end = d.find(b"\0")
    return -1 if end < 0 else (end // 4 + 1) * 4


def mutate_osc(d: bytes, rng: random.Random) -> bytes:
    op = rng.randrange(8)
    b = bytearray(d)
    if op == 0 and b:                                   # flip and replace bytes
        for _ in range(rng.randint(1, 4)):
            b[rng.randrange(len(b))] = rng.randrange(256)
    elif op == 1:                                       # truncate
        del b[rng.randrange(len(b) + 1):]
    elif op == 2 and _tags_at(d) >= 0:                  # wrong or unknown type tags
        at = _tags_at(d) + 1
        for i in range(at, min(len(b), at + rng.randint(1, 3))):
            b[i] = ord(rng.choice("ifsbhdtTFNImcr[]S?x\xff"))
    elif op == 3:                                       # a lying length (blob, element)
        at = rng.randrange(0, max(1, len(b) - 3), 4) if len(b) >= 4 else 0
        b[at:at + 4] = rng.choice((0x7FFFFFFF, 0xFFFFFFFF, 0xFFFFFFFC, 0x80000000, 0, 4096)
                                  ).to_bytes(4, "big")
    elif op == 4:                                       # non-UTF-8 or odd address bytes
        b[1:1] = rng.choice((b"\xff\xfe", b"\xc3", b"live/param/\xed\xa0\x80", b"\x00"))
    elif op == 5:                                       # wrapped in bundles, many deep
        for _ in range(rng.choice((1, 2, 30, 100))):
            b = bytearray(bundle(bytes(b)))
    elif op == 6:                                       # oversized
        b += bytes(rng.choice((MAX_PACKET, 60000)))
    else:                                               # random tail
        b += bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
    return bytes(b)


def random_datagram(rng: random.Random) -> bytes:
    head = rng.choice((b"", b"/", b"/live/param/w1\0\0", b"#bundle\0", b"#bundle\0" + bytes(8)))
    return head + bytes(rng.randrange(256) for _ in range(rng.choice((0, 3, 4, 16, 100, 2100))))


def check_parsed(result: object, d: bytes) -> int:
    """The contract of ``parse_request``; returns the number of requests."""
    assert isinstance(result, tuple) and len(result) == 2, d
    requests, problems = result
    assert isinstance(requests, list) and isinstance(problems, list), d
    for kind, text in problems:
        assert kind in PROBLEM_KINDS and isinstance(text, str) and "\n" not in text, d
    for request in requests:
        assert isinstance(request, tuple), d
        if request[0] == "param":
            _, name, value = request
            assert type(name) is str and name, d
            assert "/" not in name and ".." not in name and "\0" not in name, (name, d)
            assert type(value) in (int, float), (value, d)
        else:
            assert request[0] == "preset" and len(request) == 2, d
            assert type(request[1]) is str, d
    return len(requests)


OSC_CASES = 6000


def test_control_parser_never_raises_and_lets_no_path_through(caplog):
    rng = random.Random(SEED + 7)
    kinds: Counter = Counter()
    accepted = 0
    slowest = 0.0
    with caplog.at_level("WARNING"):
        for k in range(OSC_CASES):
            pick = k % 4
            if pick == 0:
                d, kind = valid_message(rng), "valid_message"
            elif pick == 1:
                d, kind = valid_bundle(rng, 3), "valid_bundle"
            elif pick == 2:
                d, kind = mutate_osc(rng.choice((valid_message, lambda r: valid_bundle(r, 2)))(rng),
                                     rng), "mutated"
            else:
                d, kind = random_datagram(rng), "random"
            kinds[kind] += 1
            start = time.perf_counter()
            with deadline(2.0, f"OSC case {k}: {d[:64]!r}"):
                accepted += check_parsed(parse_request(d), d)
            slowest = max(slowest, time.perf_counter() - start)
    print(f"\nOSC cases: {dict(kinds)}, requests accepted {accepted}, "
          f"slowest {slowest * 1e3:.2f} ms, log records {len(caplog.records)}")
    assert accepted > 500 and slowest < 0.1
    # parse_request is pure: nothing it parses may log (the listener rate-limits)
    assert not caplog.records, caplog.records[0].getMessage()[:200]


def test_control_parser_survives_a_bundle_element_of_negative_size(caplog):
    """Found by the fuzzer: python-osc reads a bundle element's size as a signed
    int and steps its index by it, so a size of -4 walks back onto the same
    size forever: one 20-byte UDP packet froze the control listener for good
    (logging a warning on the root logger on every turn). Now refused first."""
    for size in (-4, -20, 0, 4096):
        d = b"#bundle\0" + (1).to_bytes(8, "big") + size.to_bytes(4, "big", signed=True)
        with deadline(2.0, f"element size {size}"), caplog.at_level("WARNING"):
            requests, problems = parse_request(d + bytes(8))
        assert requests == [] and problems[0][0] == "malformed", size
    assert not caplog.records


def test_control_parser_refuses_names_with_dots_and_odd_characters():
    """Found by the fuzzer: ``/live/param/..`` and ``/live/param/a..b`` came out as
    parameter names (only "/" was refused). Names are now dotted ASCII words."""
    for name in ("..", "a..b", "motion.", ".l1", "a b", "é", "x;y", "1x"):
        requests, problems = parse_request(_message(f"/live/param/{name}", 0.5))
        assert requests == [] and problems[0][0] == "address", name
    for name in ("w1", "l1", "motion.l1", "segment.max_notes", "_x"):
        assert parse_request(_message(f"/live/param/{name}", 1))[0] == [("param", name, 1)]


def test_control_parser_does_not_log_unknown_type_tags(caplog):
    """Found by the fuzzer: python-osc logs one root-logger warning per type tag
    it does not know, so one packet of 2000 ``x`` tags wrote 2000 lines past the
    listener's rate limit. Such a packet is now refused before parsing."""
    d = b"/live/param/w1\0\0,i" + b"x" * 1997 + b"\0" * 3 + bytes(4)
    with caplog.at_level("WARNING"):
        requests, problems = parse_request(d)
    assert requests == [] and problems == [
        ("malformed", "malformed control packet ignored (unsupported OSC type tag)")]
    assert not caplog.records


def _message(address: str, value: object) -> bytes:
    builder = OscMessageBuilder(address)
    builder.add_arg(value)
    return builder.build().dgram
