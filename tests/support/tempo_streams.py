"""Real pieces as onset streams at a chosen tempo, steady or drifting, in
simulated time (for the tempo estimator, live/midi/tempo.py).

A piece's onsets are read in beats (quarters) from its file (its own tempo
map undone), then played at ``bpm``; with ``drift`` the tempo moves by that
share over ``DRIFT_S`` seconds (0.1: an accelerando of 10 % in 30 s; -0.1 a
ritardando), so the true tempo at any moment is known."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from live.config.loader import load_config
from live.midi.smf import read_midi
from live.midi.song import load_song, resolve_path

MIDI = Path(__file__).resolve().parent.parent / "data" / "midi" / "permissive"
# name: (file, whether its rhythm part is a separate channel the daemon is given)
PIECES = {
    "air": "demo",                                                     # Bach, Air (BWV 1068): 72 bpm
    "folk": str(MIDI / "folk_english_william_and_nancy_magenta.mid"),   # 6/8, melody + accompaniment
    "reel": str(MIDI / "folk_reel_sally_gardens_cre.mid"),             # 180 bpm, melody only
    "hornpipe": str(MIDI / "folk_hornpipe_boyne_water_cre.mid"),       # 150 bpm, dotted, melody only
    "jig": str(MIDI / "folk_jig_banish_misfortune_cre.mid"),           # 6/8, melody + accompaniment
    "dusty": str(MIDI / "folk_english_dusty_miller_magenta.mid"),      # 120 bpm, melody only
    "rag": str(MIDI / "ragtime_joplin_entertainer_tonejs.mid"),        # 72 bpm, piano
}
DRIFT_S = 30.0


@dataclass(frozen=True)
class Stream:
    melody: np.ndarray            # onset times (s)
    rhythm: np.ndarray            # onset times (s) of the rhythm part (empty: none)
    bpm: float                    # the tempo at the start
    drift: float

    def true_bpm(self, t: float) -> float:
        return self.bpm * (1.0 + self.drift * min(max(t, 0.0), DRIFT_S) / DRIFT_S)


@cache
def piece_beats(piece: str) -> tuple[float, np.ndarray, np.ndarray]:
    """(the file's tempo, melody onsets in beats, rhythm onsets in beats)."""
    config = load_config()
    song = load_song(PIECES[piece], config=config)
    data = read_midi(resolve_path(PIECES[piece]))
    tempi = [(e.time_s, e.message.tempo) for e in data.events if e.message.type == "set_tempo"]
    assert len({t for _, t in tempi}) <= 1, f"{piece}: a tempo map; the streams need one tempo"
    beat_s = 60.0 / song.tempo_bpm
    melody = np.array(sorted({n.onset_s for n in song.notes if not n.is_rest})) / beat_s
    rhythm = np.array([])
    if song.rhythm_source == "channel":
        channel = song.rhythm_channel - 1
        rhythm = np.array(sorted({e.time_s for e in data.events if e.message.type == "note_on"
                                  and e.message.velocity > 0 and e.message.channel == channel})) / beat_s
    return song.tempo_bpm, melody, rhythm


def _times(beats: np.ndarray, bpm: float, drift: float) -> np.ndarray:
    """Beat positions to seconds at a tempo drifting linearly in time."""
    fine = np.arange(0.0, (beats.max() if len(beats) else 0.0) + 1.0, 1.0 / 64.0)
    t = np.zeros_like(fine)
    for i in range(1, len(fine)):
        tempo = bpm * (1.0 + drift * min(t[i - 1], DRIFT_S) / DRIFT_S)
        t[i] = t[i - 1] + (fine[i] - fine[i - 1]) * 60.0 / tempo
    return np.interp(beats, fine, t)


def stream(piece: str, bpm: float, drift: float = 0.0) -> Stream:
    _, melody, rhythm = piece_beats(piece)
    start = min(melody[0], rhythm[0] if len(rhythm) else melody[0])
    return Stream(_times(melody - start, bpm, drift), _times(rhythm - start, bpm, drift)
                  if len(rhythm) else rhythm, bpm, drift)


def heard_tempo(s: Stream, until_s: float = 40.0, melody: int = 0, rhythm: int = 1
                ) -> list[tuple[float, float, float]]:
    """Play the stream into a NoteTracker estimating its tempo (simulated
    time); at each onset 4 beats or more after the first: (time, the
    tracker's tempo / the true tempo, the estimate's confidence)."""
    import mido

    from live.midi.notes import NoteTracker
    tracker = NoteTracker(melody=melody, rhythm=rhythm if len(s.rhythm) else None, tempo_auto=True)
    events = sorted([(t, melody) for t in s.melody] + [(t, rhythm) for t in s.rhythm])
    first = events[0][0]
    out = []
    for t, channel in events:
        if t > until_s:
            break
        tracker.feed(t, mido.Message("note_on", channel=channel, note=60, velocity=80))
        tracker.advance(t)
        if (t - first) * s.bpm / 60.0 >= 4.0:
            conf = tracker.tempo_estimate.confidence if tracker.tempo_estimate else 0.0
            out.append((t, tracker.tempo_bpm / s.true_bpm(t), conf))
    return out
