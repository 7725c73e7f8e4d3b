"""Songs from real MIDI files: channel choice, plausible notes, clear failures."""
from __future__ import annotations

import csv
from itertools import pairwise
from pathlib import Path

import pytest

from live.config.loader import load_config
from live.errors import MidiFileError
from live.midi.song import DEMO_FILE, load_song

DATA = Path(__file__).parent / "data" / "midi"
MANIFEST = {row["filename"]: row for row in csv.DictReader(
    (DATA / "MANIFEST.tsv").open(encoding="utf-8"), delimiter="\t")}
PIECES = sorted(p for p in MANIFEST if not p.startswith("badinput/"))
ALL_FILES = sorted(MANIFEST)
CONFIG = load_config()


def test_demo_is_bach_air_with_flute_melody_and_guitar_rhythm():
    song = load_song("demo", config=CONFIG)
    assert song.path == "demo" and DEMO_FILE.is_file()
    assert (song.melody_channel, song.rhythm_channel, song.rhythm_source) == (1, 2, "channel")
    assert song.tempo_bpm == pytest.approx(72.0, abs=0.01)
    pitched = [n for n in song.notes if not n.is_rest]
    assert 120 <= len(pitched) <= 200
    assert all(60 <= n.pitch <= 96 for n in pitched)      # a flute's range
    # the walking bass gives the Air plenty of beats, but not on every note
    beats = sum(n.is_beat for n in pitched)
    assert 0.3 * len(pitched) < beats < 0.9 * len(pitched)
    # the melody's notes and rests tile the piece's time
    assert song.notes[-1].end_s == pytest.approx(song.duration_s, abs=0.5)


@pytest.mark.parametrize("name", PIECES)
def test_real_pieces_give_plausible_notes(name):
    song = load_song(DATA / name, config=CONFIG)
    row = MANIFEST[name]
    notes = song.notes
    assert len(notes) >= 10
    assert all(a.onset_s <= b.onset_s for a, b in pairwise(notes))
    assert all(0 <= n.duration <= 64 and 0 <= n.intensity <= 120 for n in notes)
    assert all((n.pitch is None) == n.is_rest for n in notes)
    assert not any(n.is_rest and n.is_beat for n in notes)
    assert 1 <= song.melody_channel <= 16 and 1 <= song.rhythm_channel <= 16
    assert song.duration_s == pytest.approx(float(row["duration_s"]), abs=0.1)
    assert notes[-1].onset_s < song.duration_s + 1e-6
    assert any(n.is_beat for n in notes) or "prelude" in name  # see test below


def test_drum_parts_are_the_rhythm_when_channel_10_has_notes():
    song = load_song(DATA / "permissive/rock_multitrack_with_drums_magenta.mid", config=CONFIG)
    assert song.rhythm_channel == 10 and song.melody_channel != 10


def test_a_single_part_takes_its_beats_from_the_metre():
    song = load_song(DATA / "permissive/folk_reel_sally_gardens_cre.mid", config=CONFIG)
    assert song.rhythm_source == "grid" and song.rhythm_channel == song.melody_channel
    beats = [n for n in song.notes if n.is_beat]
    pitched = [n for n in song.notes if not n.is_rest]
    # a reel in eighth notes: about one note in two falls on a quarter-note beat
    assert 0.3 < len(beats) / len(pitched) < 0.7


def test_prelude_melody_never_meets_the_bass():
    # The WTC prelude's right hand starts after the left hand on every beat: with
    # beats read from the rhythm channel alone (docs/DESIGN.md §1) almost none
    # coincide (tests/test_metre_beats.py: the metre gives them).
    config = {**CONFIG, "midi": {**CONFIG["midi"], "metre_beats": "never"}}
    song = load_song(DATA / "rendered/classical_bach_wtc1_prelude1_bwv846_mutopia.mid",
                     config=config)
    assert sum(n.is_beat for n in song.notes) <= 5


def test_explicit_channels_are_checked_against_the_file():
    song = load_song("demo", melody=2, rhythm=1, config=CONFIG)
    assert (song.melody_channel, song.rhythm_channel) == (2, 1)
    with pytest.raises(MidiFileError, match="melody channel 5 has no notes"):
        load_song("demo", melody=5, config=CONFIG)


@pytest.mark.parametrize("name", ALL_FILES)
def test_every_file_loads_or_fails_with_one_line(name):
    try:
        song = load_song(DATA / name, config=CONFIG)
    except MidiFileError as err:
        message = str(err)
        assert "\n" not in message and Path(name).name in message
        return
    assert song.notes


def test_missing_file_is_a_one_line_error():
    with pytest.raises(MidiFileError) as info:
        load_song("/nonexistent/song.mid", config=CONFIG)
    assert "song.mid" in str(info.value) and "\n" not in str(info.value)
