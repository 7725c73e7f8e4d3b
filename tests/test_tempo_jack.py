"""The player's tempo through the daemon itself: a real tune (Dusty Miller,
written at 120 bpm) played 1.25x as fast (150 bpm) over a private JACK
server into the daemon's virtual port, with no MIDI clock and no --bpm. The
daemon's --stats-json says what it heard."""
from __future__ import annotations

import signal
import time

import mido
import pytest

from live.midi.file_player import play, schedule
from live.midi.output_port import open_output
from live.midi.smf import read_midi
from tests.support.daemon_proc import DaemonProcess
from tests.support.machine_load import realtime_thread
from tests.support.tempo_streams import PIECES

SPEED = 1.25
TRUE_BPM = 120.0 * SPEED
PLAY_S = 12.0


@pytest.mark.realtime
@pytest.mark.jack
def test_the_daemon_hears_the_players_tempo(jack_server, tmp_path):
    timed = [(t, m) for t, m in schedule(read_midi(PIECES["dusty"]), speed=SPEED, clock=False)
             if t < PLAY_S]
    timed.append((PLAY_S, mido.Message("control_change", channel=0, control=123, value=0)))
    daemon = DaemonProcess("--virtual", "tempo", "--api", "jack", "--melody", "1",
                           "--rhythm", "clock", "--lookahead", "0.5", "--no-vmc", "--no-control",
                           tmp_path=tmp_path).start()
    try:
        port_name = daemon.wait_for_port("tempo")
        time.sleep(0.5)
        with open_output(port_name, api="jack", virtual=False) as out, realtime_thread():
            play(tuple(timed), out.send, lead_s=0.3)   # paced as a player, whatever the load
        time.sleep(0.5)
    finally:
        daemon.stop(signal.SIGTERM)
    performer = daemon.stats()["performers"][0]
    history = performer["tempo_history"]
    print(f"\nheard {performer['tempo_bpm']:.1f} bpm ({performer['tempo_source']}, confidence "
          f"{performer['tempo_confidence']}) of {TRUE_BPM:g}; {len(history)} changes, the first "
          f"{history[0] if history else None}")
    assert performer["tempo_source"] == "estimate"
    assert performer["tempo_bpm"] == pytest.approx(TRUE_BPM, rel=0.03)
    # from 4 beats on (1.6 s after the first note) the estimate was within 3 % for
    # 90 % of the time or more, as tests/test_tempo.py asks of the estimator; not
    # all of it, because under a busy loop the player's own thread may stall and
    # play a real hiccup (once the estimate halved for 0.2 s of the 10)
    first, end = history[0][0], PLAY_S + history[0][0]
    spans = [(t, bpm) for t, bpm, _ in history]
    right = 0.0
    for (t, bpm), (t_next, _) in zip(spans, [*spans[1:], (end, None)], strict=True):
        start = max(t, first + 4 * 60.0 / TRUE_BPM)
        if t_next > start and abs(bpm / TRUE_BPM - 1.0) < 0.03:
            right += t_next - start
    assert right >= 0.9 * (end - first - 4 * 60.0 / TRUE_BPM), history
