"""The first bars of the demo as a MIDI file of their own, at the demo's fixed
tempo: the piece the live-against-offline tests replay (through JACK or on a
simulated clock)."""
from __future__ import annotations

import mido

from live.midi.song import DEMO_FILE

BPM = 72.0             # the demo's tempo: fixed so live durations equal the file's
PIECE_S = 10.0         # the first bars of the demo


def first_bars(tmp_path, seconds=PIECE_S):
    """The demo cut after ``seconds`` (notes sounding then are ended there)."""
    mid = mido.MidiFile(DEMO_FILE)
    limit = int(mido.second2tick(seconds, mid.ticks_per_beat, 833333))
    out = mido.MidiFile(type=mid.type, ticks_per_beat=mid.ticks_per_beat)
    for track in mid.tracks:
        new, now, sounding = mido.MidiTrack(), 0, set()
        for msg in track:
            now += msg.time
            if now >= limit:
                break
            if msg.type == "end_of_track":
                continue
            new.append(msg)
            if msg.type == "note_on" and msg.velocity:
                sounding.add((msg.channel, msg.note))
            elif msg.type in ("note_on", "note_off"):
                sounding.discard((msg.channel, msg.note))
        gap = limit - sum(m.time for m in new)
        for channel, note in sorted(sounding):
            new.append(mido.Message("note_off", channel=channel, note=note, time=gap))
            gap = 0
        new.append(mido.MetaMessage("end_of_track", time=gap))
        out.tracks.append(new)
    path = tmp_path / "air_first_bars.mid"
    out.save(path)
    return path
