"""live.midi.smf: every file in tests/data/midi (see its MANIFEST.tsv), mido as a
second opinion where mido reads a file right, hand-built files for each rule,
and seeded mutations for robustness (the big fuzzer lives elsewhere)."""
from __future__ import annotations

import contextlib
import csv
import random
import time
import tracemalloc
from pathlib import Path

import mido
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live.errors import MidiFileError
from live.midi import smf
from live.midi.smf import MidiData, TimedMessage, read_midi, read_midi_bytes

DATA = Path(__file__).parent / "data" / "midi"
MIDI_FILES = sorted(p.relative_to(DATA).as_posix() for p in DATA.rglob("*.mid"))
with open(DATA / "MANIFEST.tsv", newline="", encoding="utf-8") as _f:
    MANIFEST = {row["filename"]: row
                for row in csv.DictReader(_f, delimiter="\t", quoting=csv.QUOTE_NONE)}

B = "badinput/"
SCALE = [60, 62, 64, 65, 67, 69, 71, 72]  # the jazz-soft files "must play a C-major scale"

# file -> ("loads", substrings each found in some warning; none expected when empty)
#       | ("fails", substrings of the one-line message)
EXPECTED: dict[str, tuple[str, tuple[str, ...]]] = {
    B + "jazzsoft_test-2-tracks-type-0.mid": ("loads", ("format 0 with 2 tracks",)),
    B + "jazzsoft_test-2-tracks-type-1.mid": ("loads", ()),
    B + "jazzsoft_test-2-tracks-type-2.mid": ("loads", ("format 2",)),
    B + "jazzsoft_test-corrupt-file-extra-byte.mid": ("loads", ("trailing bytes", "1 at offset 275")),
    B + "jazzsoft_test-corrupt-file-missing-byte.mid": (
        "loads", ("claims 246 bytes", "last event at offset 264 is cut off", "no End-of-Track")),
    B + "jazzsoft_test-empty-file.mid": ("fails", ("empty file",)),
    B + "jazzsoft_test-illegal-message-f4.mid": ("fails", ("0xF4", "track 0", "offset 205")),
    B + "jazzsoft_test-illegal-message-f8.mid": ("loads", ("System Real-Time", "offset 208")),
    B + "jazzsoft_test-karaoke-kar.mid": ("loads", ()),
    B + "jazzsoft_test-non-midi-track.mid": ("loads", ("unknown chunk b'Junk'",)),
    B + "jazzsoft_test-not-a-midi-file.mid": ("fails", ("not a MIDI file (no MThd header)",)),
    B + "jazzsoft_test-note-on-velocity.mid": ("loads", ()),
    B + "jazzsoft_test-running-status-metaevent.mid": ("loads", ("running status carried",
                                                                 "offset 234")),
    B + "jazzsoft_test-running-status-sysex.mid": ("loads", ("running status carried",
                                                             "offset 225")),
    B + "jazzsoft_test-smpte-offset.mid": ("loads", ()),
    B + "jazzsoft_test-vlq-4-byte.mid": ("loads", ()),
    B + "magenta_example_is_drum_no_EOT.mid": ("loads", ("track 0: no End-of-Track",
                                                         "track 40: no End-of-Track")),
    B + "nfroidure_MIDIBadHeaderChunk.mid": ("fails", ("not a MIDI file",)),
    B + "nfroidure_MIDIBadHeaderFormat.mid": ("loads", ("unknown format 3",)),
    B + "nfroidure_MIDIBadHeaderLength.mid": ("fails", ("no MTrk", "MThd length 22")),
    B + "nfroidure_MIDIBadHeaderSMTPE.mid": ("fails", ("SMPTE", "16 frames/s")),
    B + "nfroidure_MIDIBadHeaderTracksNum.mid": ("loads", ("header says 2 tracks, found 1",)),
    B + "nfroidure_MIDIBadTrackHdr.mid": ("fails", ("no MTrk", "b'mTrk'")),
    B + "nfroidure_MIDIBadTrackLength.mid": ("loads", ("claims 16777275 bytes",)),
    B + "nfroidure_MIDIOkFormat1-lyrics.mid": ("loads", ()),
    B + "nfroidure_MIDIOkFormat2.mid": ("loads", ("format 2",)),
}
for _name in MIDI_FILES:
    if not _name.startswith(B):
        EXPECTED[_name] = ("loads", ())  # real pieces: clean
LOADS = [name for name in MIDI_FILES if EXPECTED[name][0] == "loads"]
# mido fails on these, we read them (the reason this module exists)
MIDO_FAILS = {B + "jazzsoft_test-corrupt-file-missing-byte.mid",
              B + "jazzsoft_test-running-status-sysex.mid",
              B + "jazzsoft_test-non-midi-track.mid",
              B + "nfroidure_MIDIBadHeaderTracksNum.mid",
              B + "nfroidure_MIDIBadTrackLength.mid"}
MIDO_AGREES = [name for name in LOADS if name not in MIDO_FAILS]


# --- hand-built files ---------------------------------------------------------

def vlq(n: int) -> bytes:
    out = [n & 0x7F]
    while n > 0x7F:
        n >>= 7
        out.append(0x80 | (n & 0x7F))
    return bytes(reversed(out))


def ev(delta: int, *data: int) -> bytes:
    return vlq(delta) + bytes(data)


EOT = ev(0, 0xFF, 0x2F, 0)


def mtrk(*events: bytes, eot: bool = True) -> bytes:
    body = b"".join(events) + (EOT if eot else b"")
    return b"MTrk" + len(body).to_bytes(4, "big") + body


def smf_file(*tracks: bytes, fmt: int = 1, division: int = 96, ntracks: int | None = None,
             header_extra: bytes = b"") -> bytes:
    n = len(tracks) if ntracks is None else ntracks
    header = fmt.to_bytes(2, "big") + n.to_bytes(2, "big") + division.to_bytes(2, "big")
    header += header_extra
    return b"MThd" + len(header).to_bytes(4, "big") + header + b"".join(tracks)


def tempo(delta: int, us: int) -> bytes:
    return ev(delta, 0xFF, 0x51, 3, *us.to_bytes(3, "big"))


SCALE_TRACK = mtrk(*(ev(0 if i == 0 else 48, 0x90, p, 100) + ev(48, 0x80, p, 0)
                     for i, p in enumerate(SCALE)))


def check_invariants(data: MidiData) -> None:
    assert isinstance(data, MidiData) and isinstance(data.events, tuple) and data.events
    assert data.format in (0, 1, 2) and data.ticks_per_beat > 0
    last_tick, last_t = 0, 0.0
    group_has_on = False
    for e in data.events:
        assert isinstance(e, TimedMessage)
        assert isinstance(e.message, (mido.Message, mido.MetaMessage))
        assert e.tick >= last_tick and e.time_s >= last_t - 1e-12
        if e.tick != last_tick:
            group_has_on = False
        msg = e.message
        is_off = msg.type == "note_off" or (msg.type == "note_on" and msg.velocity == 0)
        assert not (is_off and group_has_on), f"note-off after a note-on at tick {e.tick}"
        group_has_on |= msg.type == "note_on" and msg.velocity > 0
        assert e.time_s == pytest.approx(data.seconds_at(e.tick), abs=1e-9)
        last_tick, last_t = e.tick, e.time_s
    assert data.duration_s == data.events[-1].time_s == max(e.time_s for e in data.events)
    for w in data.warnings:
        assert isinstance(w, str) and w and "\n" not in w


def one_line_error(err: MidiFileError, name: str) -> str:
    text = str(err)
    assert "\n" not in text and "\r" not in text
    assert text.startswith(f"{name}: ") and err.path == name
    assert "reader error" not in text, text  # the safety net must never be needed
    return text


# --- the real files -----------------------------------------------------------

def test_every_file_is_in_the_manifest_and_the_table():
    assert set(MIDI_FILES) == set(MANIFEST) == set(EXPECTED)
    assert (DATA / "licenses").is_dir() and len(MIDI_FILES) == len(MANIFEST) > 40


@pytest.mark.parametrize("name", MIDI_FILES)
def test_file_outcome(name):
    outcome, needles = EXPECTED[name]
    path = DATA / name
    if outcome == "fails":
        with pytest.raises(MidiFileError) as info:
            read_midi(path)
        text = one_line_error(info.value, str(path))
        assert path.name in text
        for needle in needles:
            assert needle in text
        return
    data = read_midi(path)
    check_invariants(data)
    assert data.path == str(path)
    for needle in needles:
        assert any(needle in w for w in data.warnings), (needle, data.warnings)
    if not needles:
        assert data.warnings == ()


@pytest.mark.parametrize("name", [n for n in LOADS if n.startswith(B + "jazzsoft_")
                                  and "tracks" not in n and "kar" not in n
                                  and "velocity" not in n])
def test_tolerated_files_still_play_their_scale(name):
    data = read_midi(DATA / name)
    ons = [e for e in data.events if e.message.type == "note_on" and e.message.velocity > 0]
    assert [e.message.note for e in ons] == SCALE
    assert [e.tick for e in ons] == [96 * i for i in range(8)]
    assert data.duration_s == pytest.approx(4.0)


def _mido_channel_events(mf: mido.MidiFile) -> list[tuple[int, tuple[int, ...]]]:
    """Channel voice messages of a mido file, merged the way the contract orders them."""
    rows = []
    for track in mf.tracks:
        tick = 0
        for msg in track:
            tick += msg.time
            if not msg.is_meta and msg.type not in ("sysex", "clock"):
                off = msg.type == "note_off" or (msg.type == "note_on" and msg.velocity == 0)
                rows.append((tick, 0 if off else 1, tuple(msg.bytes())))
    rows.sort(key=lambda r: (r[0], r[1]))  # stable, like ours
    return [(tick, data) for tick, _, data in rows]


@pytest.mark.parametrize("name", MIDO_AGREES)
def test_same_messages_as_mido(name):
    mf = mido.MidiFile(DATA / name)
    data = read_midi(DATA / name)
    ours = [(e.tick, tuple(e.message.bytes())) for e in data.events if not e.message.is_meta
            and e.message.type != "sysex"]
    assert ours == _mido_channel_events(mf)
    notes = [row for row in ours if row[1][0] & 0xE0 == 0x80]
    assert notes, "a file without notes proves little"
    tempos = [(e.tick, e.message.tempo) for e in data.events if e.message.type == "set_tempo"]
    mido_tempos = sorted((sum(m.time for m in t[:i + 1]), m.tempo) for t in mf.tracks
                         for i, m in enumerate(t) if m.type == "set_tempo")
    assert sorted(tempos) == mido_tempos
    if mf.type != 2:  # mido refuses a length for format 2
        assert data.duration_s == pytest.approx(mf.length, abs=1e-6)


@pytest.mark.parametrize("name", sorted(MIDO_FAILS))
def test_mido_fails_where_we_load(name):
    with pytest.raises((OSError, EOFError, ValueError)):
        mido.MidiFile(DATA / name)
    check_invariants(read_midi(DATA / name))


@pytest.mark.parametrize("name", [n for n in MIDI_FILES if n.split("/")[0] != "badinput"])
def test_duration_matches_manifest(name):
    assert read_midi(DATA / name).duration_s == pytest.approx(
        float(MANIFEST[name]["duration_s"]), abs=0.05)


def test_big_file_parses_about_as_fast_as_mido():
    """Speed as a ratio within one run (machines here are shared): our tolerant
    reader against mido's own parser of the same 20 000-event file."""
    path = DATA / "permissive/rock_multitrack_with_drums_magenta.mid"

    def best_of(read) -> float:
        best = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            read()
            best = min(best, time.perf_counter() - start)
        return best

    data = read_midi(path)
    assert len(data.events) > 20_000 and data.format == 1
    ours = best_of(lambda: read_midi(path))
    theirs = best_of(lambda: mido.MidiFile(path))
    assert ours < 3.0 * theirs, f"{ours:.3f} s against mido's {theirs:.3f} s"


def test_tempo_change_in_the_big_file():
    data = read_midi(DATA / "permissive/rock_multitrack_with_drums_magenta.mid")
    bpms = [round(mido.tempo2bpm(e.message.tempo)) for e in data.events
            if e.message.type == "set_tempo"]
    assert bpms == [139, 120]
    assert [t[0] for t in data.tempo_map] == [0, 222]  # a change at tick 0 replaces 120 bpm


# --- timing -------------------------------------------------------------------

@pytest.mark.parametrize("code, fps", [(24, 24.0), (25, 25.0), (29, 29.97), (30, 30.0)])
def test_smpte_division(code, fps):
    per_frame = 40
    division = ((256 - code) << 8) | per_frame
    track = mtrk(tempo(0, 1_000_000),  # ignored: SMPTE time is absolute
                 ev(0, 0x90, 60, 100), ev(1000, 0x80, 60, 0), ev(1500, 0x90, 62, 90))
    data = read_midi_bytes(smf_file(track, fmt=0, division=division), "smpte.mid")
    check_invariants(data)
    ticks_per_s = fps * per_frame
    times = {(e.message.type, getattr(e.message, "note", None)): e.time_s for e in data.events}
    assert times[("note_off", 60)] == pytest.approx(1000 / ticks_per_s)
    assert times[("note_on", 62)] == pytest.approx(2500 / ticks_per_s)
    assert data.seconds_at(ticks_per_s) == pytest.approx(1.0)
    assert data.smpte_fps == ticks_per_s / per_frame and data.warnings == ()


def test_smpte_25_fps_gives_whole_seconds():
    division = (0xE7 << 8) | 40  # -25 fps x 40 ticks per frame = 1000 ticks per second
    track = mtrk(ev(0, 0x90, 60, 100), ev(1000, 0x80, 60, 0), ev(1000, 0x90, 64, 100),
                 ev(500, 0x80, 64, 0))
    data = read_midi_bytes(smf_file(track, fmt=0, division=division), "s25.mid")
    assert [e.time_s for e in data.events] == pytest.approx([0.0, 1.0, 2.0, 2.5, 2.5])
    assert data.duration_s == pytest.approx(2.5)


@pytest.mark.parametrize("division, needle", [
    ((256 - 16) << 8 | 96, "SMPTE division with 16 frames/s (only 24, 25, 29.97, 30 exist)"),
    ((256 - 25) << 8, "0 ticks per frame"),
    (0, "division of 0"),
])
def test_bad_division_fails(division, needle):
    with pytest.raises(MidiFileError) as info:
        read_midi_bytes(smf_file(SCALE_TRACK, division=division), "div.mid")
    assert needle in one_line_error(info.value, "div.mid")


def test_tempo_from_any_track_applies_globally():
    conductor = mtrk(tempo(96, 1_000_000))               # 60 bpm from beat 2
    melody = mtrk(ev(0, 0x90, 60, 100), ev(96, 0x90, 62, 100), ev(96, 0x90, 64, 100),
                  tempo(0, 250_000),                       # 240 bpm, in a melody track
                  ev(96, 0x90, 65, 100))
    data = read_midi_bytes(smf_file(conductor, melody), "tempo.mid")
    check_invariants(data)
    ons = [e.time_s for e in data.events if e.message.type == "note_on"]
    assert ons == pytest.approx([0.0, 0.5, 1.5, 1.75])
    assert data.seconds_at(144) == pytest.approx(1.0)
    assert data.seconds_at(48) == pytest.approx(0.25)
    assert [t[0] for t in data.tempo_map] == [0, 96, 192]


def test_default_tempo_is_120_bpm_even_without_a_map():
    assert MidiData("x.mid", 0, 480, (), 0.0, ()).seconds_at(960) == pytest.approx(1.0)
    data = read_midi_bytes(smf_file(SCALE_TRACK, fmt=0), "t.mid")
    assert data.seconds_at(96) == pytest.approx(0.5)


def test_merge_order_note_offs_first_and_stable():
    t0 = mtrk(ev(0, 0x90, 60, 100), ev(96, 0x90, 64, 100), ev(0, 0x80, 60, 0),
              ev(0, 0xB0, 7, 100))
    t1 = mtrk(ev(96, 0x91, 62, 100), ev(0, 0x91, 50, 0), ev(0, 0x81, 51, 0))
    data = read_midi_bytes(smf_file(t0, t1), "order.mid")
    at_96 = [(e.message.type, e.message.channel, getattr(e.message, "note", None))
             for e in data.events if e.tick == 96 and not e.message.is_meta]
    assert at_96 == [("note_off", 0, 60), ("note_on", 1, 50), ("note_off", 1, 51),
                     ("note_on", 0, 64), ("control_change", 0, None), ("note_on", 1, 62)]
    assert [e.message.type for e in data.events[-2:]] == ["end_of_track"] * 2


def test_messages_are_separate_objects():
    data = read_midi_bytes(smf_file(mtrk(ev(0, 0x90, 60, 100), ev(0, 0x90, 60, 100))), "c.mid")
    a, b = data.events[0].message, data.events[1].message
    assert a == b and a is not b and a.time == 0


# --- each rule, on a hand-built file -----------------------------------------

NOTE = ev(0, 0x90, 60, 100) + ev(96, 0x80, 60, 0)
TOLERATED = {
    "unknown chunk": (smf_file(b"XFIH\0\0\0\2ab" + mtrk(NOTE), ntracks=1),
                      "skipped unknown chunk b'XFIH' (2 bytes)"),
    "zero padding": (smf_file(mtrk(NOTE)) + bytes(512), "trailing bytes after the last chunk: 512"),
    "more tracks than the header": (smf_file(mtrk(NOTE), mtrk(NOTE), ntracks=1),
                                    "header says 1 tracks, found 2"),
    "MThd longer than 6": (smf_file(mtrk(NOTE), header_extra=b"\x12\x34"),
                           "MThd length 8 (expected 6): skipped 2 extra header bytes"),
    "format 7": (smf_file(mtrk(NOTE), fmt=7), "unknown format 7: read as format 1"),
    "active sensing": (smf_file(mtrk(ev(0, 0x90, 60, 100), ev(0, 0xFE), ev(96, 60, 0))),
                       "System Real-Time byte skipped"),
    "song position": (smf_file(mtrk(ev(0, 0xF2, 1, 2), NOTE)), "System Common message skipped"),
    "bytes after EOT": (smf_file(mtrk(NOTE, EOT, ev(0, 0x90, 1, 1), eot=False)),
                        "4 bytes after End-of-Track ignored"),
    "missing EOT": (smf_file(mtrk(NOTE, eot=False)), "track 0: no End-of-Track event"),
    "bad key signature": (smf_file(mtrk(ev(0, 0xFF, 0x59, 2, 9, 0), NOTE)),
                          "malformed meta event dropped"),
    "zero tempo": (smf_file(mtrk(tempo(0, 0), NOTE)), "malformed meta event dropped"),
    "short tempo": (smf_file(mtrk(ev(0, 0xFF, 0x51, 2, 7, 0xA1), NOTE)),
                    "malformed meta event dropped"),
    "sysex with a status byte": (smf_file(mtrk(ev(0, 0xF0, 3, 0x7E, 0x90, 0xF7), NOTE)),
                                 "sysex with a status byte inside dropped"),
    "meta length past the track": (smf_file(mtrk(NOTE, ev(0, 0xFF, 0x01, 0xFF, 0xFF, 0x7F),
                                                 eot=False)), "cut off where its chunk ends"),
    "huge track length": (b"MThd\0\0\0\6\0\0\0\1\0\x60MTrk\x7f\xff\xff\xff" + NOTE + EOT,
                          "claims 2147483647 bytes"),
    "running status across meta": (smf_file(mtrk(ev(0, 0x90, 60, 100), ev(0, 0xFF, 1, 1, 65),
                                                  ev(96, 60, 0))), "running status carried"),
}


@pytest.mark.parametrize("case", sorted(TOLERATED))
def test_tolerated(case):
    raw, needle = TOLERATED[case]
    data = read_midi_bytes(raw, "t.mid")
    check_invariants(data)
    assert any(needle in w for w in data.warnings), data.warnings
    notes = [e for e in data.events if e.message.type.startswith("note")]
    assert {(0, 60), (96, 60)} <= {(e.tick, e.message.note) for e in notes}


def test_running_status_survives_real_time_bytes_quietly():
    raw = smf_file(mtrk(ev(0, 0x90, 60, 100), ev(0, 0xF8), ev(96, 60, 0)))
    data = read_midi_bytes(raw, "rt.mid")
    assert not any("running status" in w for w in data.warnings)


def test_sysex_is_kept_as_a_mido_message():
    data = read_midi_bytes(smf_file(mtrk(ev(0, 0xF0, 4, 0x7E, 0x7F, 9, 0xF7), NOTE)), "sx.mid")
    sysex = [e.message for e in data.events if e.message.type == "sysex"]
    assert sysex == [mido.Message("sysex", data=[0x7E, 0x7F, 9])] and data.warnings == ()


def test_meta_messages_decoded():
    raw = smf_file(mtrk(ev(0, 0xFF, 0x03, 4, *b"Lead"), ev(0, 0xFF, 0x58, 4, 6, 3, 24, 8),
                        ev(0, 0xFF, 0x59, 2, 0xFD, 1), ev(0, 0xFF, 0x05, 2, *b"la"),
                        ev(0, 0xFF, 0x54, 5, 0x61, 2, 3, 4, 5), tempo(0, 600_000), NOTE))
    meta = {e.message.type: e.message for e in read_midi_bytes(raw, "m.mid").events
            if e.message.is_meta}
    assert meta["track_name"].name == "Lead" and meta["lyrics"].text == "la"
    ts = meta["time_signature"]
    assert (ts.numerator, ts.denominator, ts.clocks_per_click) == (6, 8, 24)
    assert meta["key_signature"].key == "Cm" and meta["set_tempo"].tempo == 600_000
    assert (meta["smpte_offset"].frame_rate, meta["smpte_offset"].hours) == (30, 1)


REFUSED = {
    "data byte first": (smf_file(mtrk(ev(0, 60, 100))), "data byte 0x3C with no running status"),
    "five-byte VLQ": (smf_file(mtrk(b"\x81\x80\x80\x80\x00" + bytes([0x90, 60, 1]))),
                      "longer than 4 bytes at offset 22"),
    "undefined 0xF5": (smf_file(mtrk(NOTE, ev(0, 0xF5, 1))), "illegal status byte 0xF5"),
    "status byte as data": (smf_file(mtrk(ev(0, 0x90, 60, 0x90))),
                            "status byte where a data byte belongs"),
    "header only": (smf_file(ntracks=1), "no MTrk track chunk"),
    "empty track": (smf_file(mtrk(eot=False)), "no events in 1 track chunk"),
    "MThd cut short": (b"MThd\0\0\0\6\0\1", "MThd header cut short"),
    "MThd length 4": (b"MThd\0\0\0\4\0\1\0\1" + mtrk(NOTE), "MThd length 4"),
    "RIFF": (b"RIFF\0\0\0\0RMIDdata", "not a MIDI file (no MThd header)"),
    "nothing": (b"", "empty file"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused(case):
    raw, needle = REFUSED[case]
    with pytest.raises(MidiFileError) as info:
        read_midi_bytes(raw, "r.mid")
    assert needle in one_line_error(info.value, "r.mid")


def test_event_cap(monkeypatch):
    monkeypatch.setattr(smf, "MAX_EVENTS", 10)
    raw = smf_file(mtrk(*(ev(1, 0x90, 60, 100) for _ in range(20))))
    with pytest.raises(MidiFileError, match="more than 10 events"):
        read_midi_bytes(raw, "cap.mid")
    assert len(read_midi_bytes(smf_file(mtrk(NOTE, NOTE)), "ok.mid").events) == 5


def test_warning_cap(monkeypatch):
    monkeypatch.setattr(smf, "MAX_WARNINGS", 5)
    data = read_midi_bytes(smf_file(*(mtrk(NOTE, eot=False) for _ in range(12))), "w.mid")
    assert len(data.warnings) == 6 and data.warnings[-1] == "... and 7 more warnings"


def test_file_size_cap(monkeypatch, tmp_path):
    monkeypatch.setattr(smf, "MAX_FILE_BYTES", 100)
    path = tmp_path / "big.mid"
    path.write_bytes(smf_file(SCALE_TRACK, SCALE_TRACK))
    with pytest.raises(MidiFileError, match="limit"):
        read_midi(path)


def test_lying_lengths_allocate_nothing_big():
    lying = [(DATA / B / "nfroidure_MIDIBadHeaderLength.mid").read_bytes(),
             (DATA / B / "nfroidure_MIDIBadTrackLength.mid").read_bytes(),
             b"MThd\0\0\0\6\0\0\0\1\0\x60MTrk\x7f\xff\xff\xff" + ev(0, 0xFF, 1, 0xFF, 0xFF, 0xFF, 0x7F),
             b"MThd\x7f\xff\xff\xff\0\0\0\1\0\x60" + mtrk(NOTE)]
    for raw in lying:
        tracemalloc.start()
        with contextlib.suppress(MidiFileError):
            read_midi_bytes(raw, "lie.mid")
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < 1_000_000, peak


def test_unreadable_paths(tmp_path):
    with pytest.raises(MidiFileError, match="cannot read file") as info:
        read_midi(tmp_path / "missing.mid")
    assert "missing.mid" in one_line_error(info.value, str(tmp_path / "missing.mid"))
    with pytest.raises(MidiFileError):
        read_midi(tmp_path)  # a directory


def test_accepts_str_path_and_bytearray():
    path = DATA / "permissive/folk_reel_sally_gardens_cre.mid"
    a = read_midi(str(path))
    b = read_midi_bytes(bytearray(path.read_bytes()), "sally.mid")
    assert a.events == b.events and b.path == "sally.mid"


# --- robustness: mutations ----------------------------------------------------

SEEDS = [DATA / n for n in MIDI_FILES if n.startswith(B)] + [
    DATA / "permissive/drumkit_on_channel1_funk_kit_tonejs.mid",
    DATA / "permissive/folk_english_dusty_miller_magenta.mid",
    DATA / "rendered/classical_bach_air_bwv1068_flute_guitar_mutopia.mid"]


def mutate(raw: bytes, rng: random.Random) -> bytes:
    b = bytearray(raw)
    for _ in range(rng.randint(1, 4)):
        if not b:
            b += bytes(rng.randrange(256) for _ in range(4))
        i = rng.randrange(len(b))
        op = rng.randrange(7)
        if op == 0:
            b[i] = rng.randrange(256)
        elif op == 1:
            b[i] ^= 1 << rng.randrange(8)
        elif op == 2:
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op == 3:
            del b[i:i + rng.randint(1, 16)]
        elif op == 4:
            del b[i:]
        elif op == 5:  # a lying length somewhere
            b[i:i + 4] = rng.choice([b"\x7f\xff\xff\xff", b"\xff\xff\xff\x7f", b"\0\0\0\0"])
        else:
            b[i:i] = rng.choice([b"\xf4", b"\xf8", b"\xff\x2f\x00", b"\x80\x80\x80\x80\x80",
                                 b"MTrk", b"\xf0\x7f"])
    return bytes(b)


def load_or_refuse(raw: bytes) -> None:
    try:
        data = read_midi_bytes(raw, "fuzz.mid")
    except MidiFileError as err:
        one_line_error(err, "fuzz.mid")
    else:
        check_invariants(data)


def test_seeded_mutations_load_or_refuse():
    rng = random.Random(20240601)
    seeds = [p.read_bytes() for p in SEEDS]
    start = time.perf_counter()
    for _ in range(600):
        raw = mutate(rng.choice(seeds), rng)
        t = time.perf_counter()
        load_or_refuse(raw)
        assert time.perf_counter() - t < 1.0
    assert time.perf_counter() - start < 30


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200), st.sampled_from([0, 1, 2, 5]), st.integers(0, 0xFFFF))
def test_arbitrary_track_bytes_load_or_refuse(body, fmt, division):
    header = b"MThd\0\0\0\6" + fmt.to_bytes(2, "big") + b"\0\1" + division.to_bytes(2, "big")
    load_or_refuse(header + b"MTrk" + len(body).to_bytes(4, "big") + body)
    load_or_refuse(header + b"MTrk\0\0\1\0" + body)  # claims more than is there
