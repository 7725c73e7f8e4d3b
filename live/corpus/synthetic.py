"""A synthetic corpus made on the fly for ``bench batch`` and the tests:
files of varied lengths (a melody over a drum part or a bass line, at varied
tempos), some of them broken as real corpora have them (empty, not MIDI, a header
cut short, a division of zero, no tracks). The same ``seed`` makes the same bytes."""
from __future__ import annotations

import io
import math
import random
from dataclasses import dataclass
from pathlib import Path

import mido

GOOD = "good"
BROKEN_KINDS = ("empty", "not midi", "header cut short", "zero division", "no tracks")
PER_FOLDER = 100            # files per sub-folder, so the outputs mirror a tree
TICKS = 480


@dataclass(frozen=True, slots=True)
class Made:
    path: Path
    kind: str               # GOOD or one of BROKEN_KINDS
    seconds: float          # the music's length asked for (0 for a broken file)


def piece_bytes(rng: random.Random, seconds: float) -> bytes:
    """A type-1 file of about ``seconds``: a melody on channel 1, and drums
    on channel 10 or a bass line on channel 2."""
    bpm = rng.uniform(70.0, 170.0)
    beats = max(2, int(seconds * bpm / 60.0))
    song = mido.MidiFile(type=1, ticks_per_beat=TICKS)
    tempo = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm), time=0)])
    melody = mido.MidiTrack()
    pitch, left = rng.randint(64, 76), beats * TICKS
    while left > 0:
        length = min(left, rng.choice((TICKS // 2, TICKS, TICKS, 2 * TICKS)))
        pitch = min(88, max(55, pitch + rng.randint(-4, 4)))
        melody.append(mido.Message("note_on", channel=0, note=pitch, velocity=rng.randint(50, 110)))
        melody.append(mido.Message("note_off", channel=0, note=pitch, time=length))
        left -= length
    drums = rng.random() < 0.5
    second = mido.MidiTrack()
    for beat in range(beats):
        note, channel = (36 if beat % 2 == 0 else 38, 9) if drums else (rng.randint(36, 48), 1)
        second.append(mido.Message("note_on", channel=channel, note=note, velocity=90))
        second.append(mido.Message("note_off", channel=channel, note=note, time=TICKS))
    song.tracks.extend([tempo, melody, second])
    buf = io.BytesIO()
    song.save(file=buf)
    return buf.getvalue()


def broken_bytes(rng: random.Random, kind: str) -> bytes:
    """A file no reader can take, of one of BROKEN_KINDS."""
    if kind == "empty":
        return b""
    if kind == "not midi":
        return b"this is not a MIDI file\n"
    good = piece_bytes(rng, 10.0)
    if kind == "header cut short":
        return good[:12]
    if kind == "zero division":
        return good[:12] + b"\x00\x00" + good[14:]
    return good[:14]            # no tracks: the header alone


def write_corpus(folder: str | Path, count: int, seed: int = 0, broken_every: int = 20,
                 min_s: float = 5.0, max_s: float = 180.0) -> list[Made]:
    """``count`` files under ``folder`` (in sub-folders of PER_FOLDER), every
    ``broken_every``-th broken; lengths log-uniform in [min_s, max_s]."""
    rng = random.Random(seed)
    made = []
    for index in range(count):
        path = Path(folder) / f"part{index // PER_FOLDER:03d}" / f"piece{index:05d}.mid"
        path.parent.mkdir(parents=True, exist_ok=True)
        if broken_every and index % broken_every == broken_every - 1:
            kind = BROKEN_KINDS[(index // broken_every) % len(BROKEN_KINDS)]
            path.write_bytes(broken_bytes(rng, kind))
            made.append(Made(path, kind, 0.0))
            continue
        seconds = math.exp(rng.uniform(math.log(min_s), math.log(max_s)))
        path.write_bytes(piece_bytes(rng, seconds))
        made.append(Made(path, GOOD, seconds))
    return made
