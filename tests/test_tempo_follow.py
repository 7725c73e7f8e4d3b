"""The player's tempo in the live motion: real pieces rewritten at tempi other
than 120 and played as from a keyboard (no MIDI clock, no tempo map) into the
daemon's performer on a simulated clock (live/bench/follow_replay.py), once
told the tempo (``--bpm``) and once hearing it (``--tempo auto``), each against
the offline render of the same file, which knows its tempo. The table of
every case is ``live-motion bench follow --played-at`` (docs/DESIGN.md §1).

What the look-ahead buys: the show's first notes wait in it for the tempo
(live/runtime/performer.py ``_timed``), so none is planned at the 120 bpm
default or at a guess from three or four onsets (the old performer failed
the long look-ahead and first-notes tests here)."""
from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from live.bench.follow_replay import measure, replay, with_offline_rho_ref
from live.config.loader import load_config
from live.midi.edits import retempoed
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.midi.song import DEMO_FILE, load_song
from live.runtime.band import PerformerSetup, build_performers
from tests.support.tempo_streams import PIECES

LONG_MARGIN_M = 0.03     # at a look-ahead longer than the piece: heard within 3 cm RMS of given ...
LONG_GAP_MARGIN = 0.02   # ... and the played segmentation's DP cost within 2 % of given's
# At 4 s the forced commits already put the hand 7-24 cm RMS from offline with
# the tempo given; hearing it may move a few more boundaries (a first estimate
# an octave off until its fourth beat, a passage of sixteenths heard at double
# tempo for a bar: the Air at 90 and 150 is 3.5 cm further, its cost gap 0.13 higher).
SHORT_MARGIN_M = 0.05
SHORT_GAP_MARGIN = 0.15
RIGHT = 0.03             # a tempo within 3 % of the true one (tests/test_tempo.py)


@cache
def _played(piece: str, bpm: float, lookahead: float | None, tempo: float | str,
            tmp: str) -> dict[str, float]:
    path = _rewritten(piece, bpm, tmp)
    config = with_offline_rho_ref(load_config(), path)
    seconds = lookahead if lookahead is not None else load_song(path).duration_s + 5.0
    return measure(replay(path, seconds, config, tempo=tempo))


def _rewritten(piece: str, bpm: float, tmp: str) -> str:
    source = str(DEMO_FILE) if PIECES[piece] == "demo" else PIECES[piece]
    return str(retempoed(source, f"{tmp}/{piece}-{bpm:g}.mid", bpm))


@pytest.fixture(scope="module")
def tmp(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("tempo"))


@pytest.mark.parametrize("piece,bpm", [("jig", 72), ("jig", 150)])
def test_at_a_long_lookahead_the_heard_tempo_plays_as_close_to_offline_as_given(tmp, piece, bpm):
    given = _played(piece, bpm, None, float(bpm), tmp)
    heard = _played(piece, bpm, None, "auto", tmp)
    print(f"\n{piece} at {bpm}: rh {given['offline_rms_m']:.4f} / {heard['offline_rms_m']:.4f} m "
          f"from offline, cost gap {given['cost_gap']:.3f} / {heard['cost_gap']:.3f} (given / heard)")
    assert given["offline_rms_m"] < 0.001           # nothing forced: the tempo given plays offline
    assert heard["offline_rms_m"] <= given["offline_rms_m"] + LONG_MARGIN_M
    assert heard["cost_gap"] <= given["cost_gap"] + LONG_GAP_MARGIN


@pytest.mark.parametrize("piece,bpm", [("air", 90), ("air", 150), ("jig", 90), ("folk", 150)])
def test_at_the_default_lookahead_the_heard_tempo_plays_about_as_close_as_given(tmp, piece, bpm):
    given = _played(piece, bpm, 4.0, float(bpm), tmp)
    heard = _played(piece, bpm, 4.0, "auto", tmp)
    print(f"\n{piece} at {bpm}: rh {given['offline_rms_m']:.3f} / {heard['offline_rms_m']:.3f} m "
          f"from offline, cost gap {given['cost_gap']:.3f} / {heard['cost_gap']:.3f} (given / heard)")
    assert heard["offline_rms_m"] <= given["offline_rms_m"] + SHORT_MARGIN_M
    assert heard["cost_gap"] <= given["cost_gap"] + SHORT_GAP_MARGIN


@pytest.mark.parametrize("piece,bpm", [("air", 90), ("air", 150), ("jig", 150), ("folk", 90)])
def test_the_first_notes_are_timed_at_the_tempo_their_window_gives(tmp, piece, bpm):
    """At 4 s, the notes of the first segments (the first 4 s) are planned at
    the player's tempo, none at the 120 bpm default; every note is planned
    once, in order."""
    path = _rewritten(piece, bpm, tmp)
    data = read_midi(path)
    perf = build_performers(load_config(), PerformerSetup(vmc=None), data, 4.0, None,
                            tempo_auto=True)[0]
    start, tick = 100.0, 0.01
    messages = schedule(data, clock=False)
    planned, i, t = [], 0, 0.0
    while t < 12.0:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(start + messages[i][0], messages[i][1])
            i += 1
        planned += perf.advance(start + t)
        t += tick
    notes = [n for segment in planned for n in segment.notes]
    first = [n for n in notes if n.onset_s < start + 4.0]
    assert first and notes[0].onset_s == pytest.approx(start + messages[0][0], abs=0.01)
    bpms = np.array([60.0 / 4.0 / n.sixteenth_s for n in first])
    assert np.all(np.abs(bpms / bpm - 1.0) < RIGHT), bpms
    onsets = [n.onset_s for n in notes]
    assert onsets == sorted(onsets) and len(set(onsets)) == len(onsets)
