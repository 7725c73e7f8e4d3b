"""live.midi.file_player (the pure schedule, the paced runner on a fake clock) and
``live-motion replay`` through a private JACK server into live.midi.ports."""
from __future__ import annotations

import io
import itertools
import os
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import mido
import pytest

from live import cli
from live.midi import file_player as player
from live.midi import ports
from live.midi.smf import read_midi, read_midi_bytes
from tests.support.jack import wait_until

pytestmark = pytest.mark.realtime

DEMO = Path(__file__).resolve().parent.parent / "live" / "data" / "bach_air_bwv1068.mid"
ROOT = DEMO.parent.parent.parent


@pytest.fixture(scope="module")
def bach():
    return read_midi(DEMO)


def file_messages(data):
    return [e for e in data.events if not isinstance(e.message, mido.MetaMessage)]


def small_file(tempi=(500_000,), notes=4, ticks_per_beat=96) -> bytes:
    """One track: a tempo change at each beat boundary from ``tempi``, ``notes`` quarter notes."""
    mid = mido.MidiFile(ticks_per_beat=ticks_per_beat)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    for i in range(notes):
        if i < len(tempi):
            track.append(mido.MetaMessage("set_tempo", tempo=tempi[i], time=0))
        track.append(mido.Message("note_on", note=60 + i, velocity=80, time=0))
        track.append(mido.Message("note_off", note=60 + i, velocity=0, time=ticks_per_beat))
    buf = io.BytesIO()
    mid.save(file=buf)
    return buf.getvalue()


# --- schedule (pure) ------------------------------------------------------------

def test_schedule_keeps_the_file_in_order(bach):
    events = player.schedule(bach, clock=False)
    expected = file_messages(bach)
    assert [m for _, m in events] == [e.message for e in expected]
    times = [t for t, _ in events]
    assert times == sorted(times)
    assert all(b - a >= player.DEFAULT_MIN_GAP_S - 1e-12 for a, b in itertools.pairwise(times))
    # spacing only pushes chords apart: nothing moves by more than a few ms
    assert max(t - e.time_s for t, e in zip(times, expected, strict=True)) < 0.005


def test_schedule_clock_start_stop(bach):
    events = player.schedule(bach)
    kinds = [m.type for _, m in events]
    assert kinds[0] == "start" and kinds[1] == "clock" and kinds[-1] == "stop"
    assert kinds.count("start") == kinds.count("stop") == 1
    clocks = [t for t, m in events if m.type == "clock"]
    beat_s = 833_333 / 1e6  # the file's tempo: 72 bpm
    assert len(clocks) == pytest.approx(bach.duration_s / beat_s * 24, abs=1.5)
    gaps = [b - a for a, b in itertools.pairwise(clocks)]
    assert statistics.median(gaps) == pytest.approx(beat_s / 24, rel=1e-6)
    assert max(gaps) < beat_s / 24 + 0.003  # a chord right after a clock shifts it a little
    assert events[-1][0] >= bach.duration_s


def test_schedule_clock_follows_tempo_changes():
    data = read_midi_bytes(small_file(tempi=(500_000, 250_000)), "tempo.mid")
    clocks = [t for t, m in player.schedule(data, min_gap_s=0.0) if m.type == "clock"]
    gaps = [round(b - a, 6) for a, b in itertools.pairwise(clocks)]
    assert gaps[:24] == [round(0.5 / 24, 6)] * 24  # first beat at 120 bpm
    assert gaps[24:48] == [round(0.25 / 24, 6)] * 24  # then 240 bpm


def test_schedule_speed(bach):
    one = player.schedule(bach, clock=False, min_gap_s=0.0)
    two = player.schedule(bach, speed=2.0, clock=False, min_gap_s=0.0)
    assert [m for _, m in one] == [m for _, m in two]
    assert all(b == pytest.approx(a / 2) for (a, _), (b, _) in zip(one, two, strict=True))
    with pytest.raises(ValueError, match="speed"):
        player.schedule(bach, speed=0.0)


# --- play on a fake clock (no sleeping) ------------------------------------------

class FakeClock:
    def __init__(self, overshoot: float = 0.0003) -> None:
        self.t = 100.0
        self.overshoot = overshoot

    def now(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.t += max(s, 0.0) + self.overshoot


def test_play_sends_on_absolute_deadlines(bach):
    events = player.schedule(bach)
    clock = FakeClock(overshoot=0.00005)  # each sleep wakes 50 us late, as Linux does
    sent = []
    report = player.play(events, lambda m: sent.append((clock.t, m)), now=clock.now, sleep=clock.sleep)
    assert [m for _, m in sent] == [m for _, m in events]
    errors = [t - (report.t0 + at) for (t, _), (at, _) in zip(sent, events, strict=True)]
    assert min(errors) >= 0.0 and max(errors) < 0.002
    # nothing accumulates: a message with room before it is late by one overshoot at most
    for k in range(1, len(events)):
        if events[k][0] - events[k - 1][0] > 0.005:
            assert errors[k] <= clock.overshoot + 1e-9
    assert not report.interrupted and report.sent == report.total == len(events)


def test_play_catches_up_paced_after_a_stall():
    events = [(i * 0.001, mido.Message("clock")) for i in range(20)]
    clock = FakeClock(overshoot=0.0)
    sent = []

    def send(m):
        sent.append(clock.t)
        if len(sent) == 1:
            clock.t += 0.015  # a 15 ms stall: 15 messages are now overdue

    player.play(events, send, now=clock.now, sleep=clock.sleep, min_gap_s=0.0002)
    gaps = [b - a for a, b in itertools.pairwise(sent)]
    assert min(gaps) >= 0.0002 - 1e-12  # overdue messages go out paced, never in a burst


def test_play_stop_releases_sounding_notes():
    events = [(0.0, mido.Message("start")), (0.0, mido.Message("note_on", channel=2, note=64, velocity=90)),
              (0.1, mido.Message("note_on", channel=2, note=67, velocity=90)),
              (0.2, mido.Message("note_off", channel=2, note=64)),
              (5.0, mido.Message("note_off", channel=2, note=67))]
    stop = threading.Event()
    sent: list[mido.Message] = []

    def send(m: mido.Message) -> None:
        sent.append(m)
        if m.type == "note_off" and m.note == 64:
            stop.set()

    report = player.play(events, send, stop=stop)
    assert report.interrupted and report.sent == 4
    tail = sent[4:]
    assert tail[0] == mido.Message("note_off", channel=2, note=67, velocity=0)
    assert mido.Message("control_change", channel=2, control=123, value=0) in tail
    assert tail[-1].type == "stop"


# --- through JACK ---------------------------------------------------------------

def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q / 100 * (len(values) - 1))))]


def align(events, received, t0, recent=64):
    """Match each received message to the message sent for it: the next equal
    one in ``events`` (``(at, message)``, sent at ``t0 + at``) that had been
    sent by the time it arrived. Returns ``(matches, repeats)``: ``(received
    index, events index)`` pairs, and the received indices that matched
    nothing sent yet but equal a message among the last ``recent`` matched (a
    JACK cycle handed over twice, which a missed cycle can cause). Anything
    else (altered, invented, out of order) fails the assertion."""
    matches, repeats, k = [], [], 0
    for i, stamped in enumerate(received):
        j = k
        while j < len(events) and t0 + events[j][0] <= stamped.time + 0.001 \
                and events[j][1] != stamped.message:
            j += 1
        if j < len(events) and t0 + events[j][0] <= stamped.time + 0.001:
            matches.append((i, j))
            k = j + 1
            continue
        assert stamped.message in [m for _, m in events[max(0, k - recent):k]], (
            f"received #{i} {stamped.message} out of order or never sent; "
            f"received before it: {[s.message for s in received[max(0, i - 4):i]]}")
        repeats.append(i)
    return matches, repeats


@pytest.mark.jack
def test_replay_bach_through_jack(jack_server, bach):
    """The whole file at 4x through a virtual output into open_input: the
    messages arrive in order, within a few ms of their deadlines."""
    speed = 4.0
    events = player.schedule(bach, speed=speed)
    xruns_before = jack_server.xruns()
    with ports.open_output("lm-replay", api="jack", virtual=True) as out, \
            ports.open_input(out.name, api="jack") as inp:
        report = player.play(events, out.send, lead_s=0.05)
        got, pull = collector(inp.queue)
        wait_until(lambda: len(pull()) >= len(events), timeout=3.0)
    assert not report.interrupted and out.send_failures == 0
    matches, repeats = align(events, got, report.t0)
    lost = len(events) - len(matches)
    xruns = jack_server.xruns() - xruns_before
    if lost or repeats:
        # JACK drops, or hands over twice, the MIDI of a cycle it misses; that needs an xrun on record
        assert xruns > 0 and lost + len(repeats) <= min(4 * xruns, len(events) // 50), \
            f"{lost} lost and {len(repeats)} repeated of {len(events)} messages with {xruns} xruns"
        print(f"\n{lost} message(s) lost and {len(repeats)} repeated in {xruns} JACK xruns "
              "(loaded machine, no real-time priority)")
    assert got[0].message.type == "start" and got[-1].message.type == "stop"
    notes = [(got[i], events[j][0]) for i, j in matches
             if got[i].message.type in ("note_on", "note_off")]
    assert len(notes) >= sum(m.type in ("note_on", "note_off") for _, m in events) - lost
    errors = [s.time - (report.t0 + t) for s, t in notes]
    med, p99 = statistics.median(errors), percentile(errors, 99)
    print(f"\nJACK replay timing error: median {med * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms, "
          f"min {min(errors) * 1e3:.2f} ms, max {max(errors) * 1e3:.2f} ms over {len(errors)} notes")
    print(f"{xruns} JACK xruns; sender lateness median {report.late_median_s * 1e3:.2f} ms, max {report.late_max_s * 1e3:.2f} ms")
    period = jack_server.period_s
    assert min(errors) > -0.001
    assert med < period + 0.002  # JACK hands MIDI over at period boundaries (5.3 ms here)
    # the tail is only JACK's when JACK and the sender (a thread of this process) kept up:
    # a starved test process sends late and stamps late, which says nothing of the path
    if jack_server.xruns() == xruns_before and report.late_max_s < period:
        assert p99 < 2 * period + 0.005


def collector(q):
    """A list that ``pull()`` fills from the StampedQueue ``q`` (for wait_until)."""
    got: list = []

    def pull():
        got.extend(q.drain())
        return got
    return got, pull


def run_cli(args, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "live", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.jack
def test_cli_replay_into_existing_port(jack_server, tmp_path):
    midi = tmp_path / "four.mid"
    midi.write_bytes(small_file(tempi=(250_000,), notes=4))
    xruns_before = jack_server.xruns()
    with ports.open_input(virtual_name="lm-sink", api="jack") as inp:
        proc = run_cli(["replay", str(midi), "--to", "lm-sink", "--api", "jack"])
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err
        stamped, pull = collector(inp.queue)
        assert wait_until(lambda: any(s.message.type == "stop" for s in pull())), (jack_server.xruns() - xruns_before, [s.message for s in stamped][-5:])
        got = [s.message for s in stamped]
    assert "into output" in out and inp.name in out
    assert [m.note for m in got if m.type == "note_on"] == [60, 61, 62, 63]
    assert got[0].type == "start" and got[-1].type == "stop"
    clocks, xruns = sum(m.type == "clock" for m in got), jack_server.xruns() - xruns_before
    # a missed JACK cycle drops or repeats what it carried (a clock, here)
    assert abs(clocks - 4 * 24) <= 2 * xruns, (clocks, xruns, jack_server.log_tail(5))


@pytest.mark.jack
def test_cli_replay_ctrl_c_sends_all_notes_off(jack_server):
    proc = run_cli(["replay", "demo", "--to", "lm-ctrlc", "--virtual", "--api", "jack", "--lead", "0"])
    try:
        assert wait_until(lambda: any("lm-ctrlc" in n for n in ports.list_ports("jack")[0]), timeout=10)
        name = next(n for n in ports.list_ports("jack")[0] if "lm-ctrlc" in n)
        with ports.open_input(name, api="jack") as inp:
            stamped, pull = collector(inp.queue)
            assert wait_until(lambda: sum(s.message.type == "note_on" for s in pull()) > 3, timeout=10)
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=10)
            time.sleep(0.05)
            got = [s.message for s in pull()]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "stopped after" in err and "Traceback" not in err
    assert any(m.type == "control_change" and m.control == 123 for m in got), (jack_server.xruns(), got[-5:], err)
    assert got[-1].type == "stop"


def test_cli_replay_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.mid"
    bad.write_bytes(b"not a midi file")
    assert cli.main(["replay", str(bad), "--to", "x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("live-motion: error:") and str(bad) in err and err.count("\n") == 1
