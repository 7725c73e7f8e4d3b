"""Faults against the running daemon (docs/DESIGN.md §8, docs/FAULTS.md): each test starts the
real ``live-motion run`` process, attacks it from outside and judges it only
by what an outsider sees: its VMC and plain OSC datagrams (kernel-stamped, so a
stall of the test process is not mistaken for one of the daemon), the MIDI it
forwards, ``jack_lsp``, /proc, its stderr, its exit code and its
``--stats-json``. Nothing on the path under test is mocked.

Each test prints what it measured (``pytest -s``); docs/FAULTS.md reports the
figures. Timing bounds are for a loaded two-core machine running jackd without
real-time priority: a frame gap is a fault when it passes MAX_GAP_S, a dozen
frames, while the gaps measured under these faults stay under 0.1 s. MIDI that
JACK drops in a cycle it missed (an xrun in its log) is attributed to JACK;
without an xrun on record nothing may be missing.
"""
from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import random
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import mido
import numpy as np
import pytest
from pythonosc.osc_message_builder import OscMessageBuilder

from live.body.rig import DEFAULT_RIG, forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.config.schema import Bool, Choice, Float, FloatList, Int, OptionalFloat
from live.config.sections import SCHEMA
from live.midi.output_port import open_output
from live.midi.polled_input import open_input
from live.midi.sources import RETRY_S
from live.motion.params import MotionParams
from live.runtime.control import live_keys
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.faultkit import (
    Inotify,
    KernelStampedRecorder,
    MidiSinkProcess,
    frame_times,
    free_udp_port,
    jack_peers,
    jack_ports,
    osc_events,
    poses,
    rotation_gap_deg,
    rss_kb,
    udp_bindings,
    wait_for,
    window,
)
from tests.support.jack import JackServer
from tests.support.midi_flood import MELODY, flood_messages, kinds
from tests.support.oscwire import hanim_pose, vmc_frames

pytestmark = pytest.mark.realtime

FPS = 60.0
LOOKAHEAD = 0.5
MAX_NOTE_S = 10.0        # midi.max_note_s in the shipped config
SIXTEENTH_S = 0.125      # at the fixed 120 bpm below
LIVE = ("--api", "jack", "--melody", "1", "--rhythm", "2", "--bpm", "120",
        "--lookahead", str(LOOKAHEAD), "--fps", str(FPS))
MAX_GAP_S = 0.2          # "a few frames": 12 at 60 fps, on a loaded box
# ... but once, as a killed JACK server comes back: python-rtmidi holds the
# interpreter while it closes the dead server's clients and opens new ones
# (live/midi/sources.py), and with a busy loop on the other core that took
# 0.22-0.55 s here (0.63 s on a busier machine); frames pause that long once,
# then go on, for no longer than the same ports take to open in the test
RESTART_GAP_S = 0.6
MIN_RATE = 0.9           # share of the frame rate that must arrive through a fault
RECONNECT_S = 2.0        # docs/FAULTS.md: input back within 2 s of the port's return


def play_notes(out, pitches, on_s=0.15, off_s=0.05, channel=0):
    """Play each pitch (note_on, ``on_s``, note_off, ``off_s``); the note_on send times."""
    times = []
    for pitch in pitches:
        times.append(time.perf_counter())
        out.send(mido.Message("note_on", channel=channel, note=pitch, velocity=80))
        time.sleep(on_s)
        out.send(mido.Message("note_off", channel=channel, note=pitch))
        time.sleep(off_s)
    return times


def notes_received(osc):
    """(pitch, velocity, duration_s) of every /live/note, in order."""
    return [args for _, args in osc_events(osc.datagrams, "/live/note")]


def assert_notes_arrived(osc, pitches, xruns, what):
    got = [args[0] for args in notes_received(osc)]
    missing = [p for p in pitches if p not in got]
    if missing:   # JACK drops MIDI in a cycle it missed; then an xrun is on record
        assert xruns > 0 and len(missing) <= xruns, f"{what}: notes {missing} lost with {xruns} xruns"
        print(f"  {what}: {len(missing)} note(s) lost in {xruns} JACK xruns")


def no_traceback(daemon):
    err = daemon.stderr()
    assert "Traceback" not in err and "Exception" not in err, err[-3000:]
    return err


@pytest.fixture
def spawn(tmp_path):
    """Start daemons; whatever a test leaves running is killed."""
    started: list[DaemonProcess] = []

    def start(*args, env=None):
        daemon = DaemonProcess(*args, tmp_path=tmp_path, env=env).start()
        started.append(daemon)
        return daemon

    yield start
    for daemon in started:
        if daemon.proc is not None and daemon.proc.poll() is None:
            daemon.proc.kill()
            daemon.proc.wait(5)
        with contextlib.suppress(Exception):
            daemon._err.close()


@pytest.fixture
def own_jack(monkeypatch):
    """A JACK server of this test's own, under a fixed name so that it can be
    killed and started again as the same server; this process and the daemons
    it starts talk to it."""
    server = JackServer(f"lmfault-{os.getpid()}")
    server.start()
    monkeypatch.setenv("JACK_DEFAULT_SERVER", server.name)
    try:
        yield server
    finally:
        if server.proc is None:
            # killed and not restarted: JACK2 keeps a SIGKILLed server's slot in its
            # registry (8 in all, /dev/shm/jack-shm-registry) until a server of the
            # same name starts; start it once more so that the slot is freed
            with contextlib.suppress(Exception):
                server.start()
        server.stop()


def port_ending(suffix):
    hits = [p for p in jack_ports() if p.endswith(suffix)]
    return hits[0] if hits else None


# --- JACK and the MIDI source ----------------------------------------------------------

@pytest.mark.jack
def test_jack_server_killed_and_restarted(own_jack, spawn, tmp_path):
    """kill -9 jackd under a daemon following its virtual port, 1.5 s without a
    server, start it again under the same name: frames never stop, the avatar
    eases to rest, the input is back within 2 s and later notes arrive."""
    server = own_jack
    synth_name = f"synth-{os.getpid()}"
    synth = MidiSinkProcess(synth_name)       # MIDI thru goes here (a child: it dies with the server)
    still = tmp_path / "still.yaml"           # at rest means the ready pose itself: no idle breath
    still.write_text("motion:\n  idle: 0\n")
    with KernelStampedRecorder() as vmc, KernelStampedRecorder() as osc:
        daemon = spawn("--virtual", "fault", *LIVE, "--vmc", f"127.0.0.1:{vmc.port}",
                       "--osc", f"127.0.0.1:{osc.port}", "--no-control", "--midi-out", synth_name,
                       "--config", str(still))
        port = daemon.wait_for_port(":fault")
        time.sleep(1.0)
        with open_output(port, api="jack", virtual=False) as out:
            play_notes(out, [60, 62, 64, 65, 67])
            out.send(mido.Message("note_on", channel=0, note=69, velocity=90))  # its note_off dies with the server
            t_in_flight = time.perf_counter()
            # the server dies once the note's cue is out (a beat window after it began;
            # a busy loop delayed it past a fixed 0.3 s once), or 2 s on: a daemon that
            # held the cue to the note's end then shows in the duration asserted below
            wait_for(lambda: any(args[0] == 69 for args in notes_received(osc)), 2.0, 0.02)
            time.sleep(0.1)
        xruns_before = server.xruns()
        t_kill = time.perf_counter()
        server.proc.kill()
        server.proc.wait(5)
        server.proc = None
        time.sleep(0.2)
        before_kill = synth.drain()
        synth.stop()
        time.sleep(1.5)
        t_spawn = time.perf_counter()
        server.start()                               # returns once jack_wait sees it
        t_ready = time.perf_counter()
        back = wait_for(lambda: port_ending(":fault") and time.perf_counter(), 10.0, 0.05)
        assert back, f"the daemon's port never came back: {daemon.stderr()[-2000:]}"
        t_back = back
        assert daemon.proc.poll() is None, daemon.stderr()
        # the synth went with the server; the daemon's thru is back as a virtual output
        thru_out = wait_for(lambda: port_ending(f":{synth_name}"), 5.0)
        assert thru_out, daemon.stderr()
        time.sleep(0.5)
        with open_input(thru_out, api="jack") as synth_again, \
                open_output(port_ending(":fault"), api="jack", virtual=False) as out:
            play_notes(out, [72, 74, 76, 77, 79])
            time.sleep(LOOKAHEAD + 1.0)
            after_restart = [m.message for m in synth_again.queue.drain()]
        # what the daemon's reconnect does with the interpreter held (a virtual
        # input and output opened on the new server), timed here on the same
        # server and machine: the frames' one pause may take that long
        t_open = time.perf_counter()
        with open_input(virtual_name=f"baseline-in-{os.getpid()}", api="jack"), \
                open_output(f"baseline-out-{os.getpid()}", api="jack", virtual=True):
            reopen_s = time.perf_counter() - t_open
        exit_s = daemon.stop()
        xruns_after = server.xruns()
    stats = daemon.stats()
    err = no_traceback(daemon)
    times = frame_times(vmc.datagrams)
    rate, gap, _ = window(times, t_kill - 0.5, t_back + 1.5)
    frames = poses(vmc.datagrams)
    ready = frames[0][1]
    # the note in flight ends when the loss is seen (All Notes Off), which can take
    # the dead server's client a second or two; the avatar is then shown at rest
    # (the notes after the return are sent half a second after it, shown a look-ahead later)
    rested = min(rotation_gap_deg(b, ready) for t, b in frames
                 if t_kill < t <= t_back + 0.5 + LOOKAHEAD)
    steps = [(ta, rotation_gap_deg(a, b)) for (ta, a), (_, b) in zip(frames, frames[1:], strict=False)]
    music_step = max(d for t, d in steps if t_kill - 3.0 < t < t_kill)
    outage_step = max(d for t, d in steps if t_kill < t < t_back)
    # No jump: the wrists (FK of the received poses) step no further than the
    # music made them or the body's speed limit allows in a frame. (A joint's
    # rotation alone is no measure: the elbow's contact swivel turns the upper
    # arm fast where a planned lead-in crosses toward the chest.)
    rig = load_rig(DEFAULT_RIG)
    wrists = [rig.index("r_wrist"), rig.index("l_wrist")]
    reached = [(t, forward_kinematics(rig, hanim_pose(rig, m)).positions[wrists])
               for t, m in vmc_frames(vmc.datagrams)]
    # per frame of the stream: a frame lost in the outage (a gap) doubles a step, not the speed
    hops = [(ta, float(np.linalg.norm(b - a, axis=1).max()) / max(1, round((tb - ta) * FPS)))
            for (ta, a), (tb, b) in zip(reached, reached[1:], strict=False)]
    music_hop = max(d for t, d in hops if t_kill - 3.0 < t < t_kill)
    outage_hop = max(d for t, d in hops if t_kill < t < t_back)
    received = {args[0]: args for args in notes_received(osc)}
    print(f"\nJACK killed: server back {t_ready - t_spawn:.2f} s after jackd was started, "
          f"input back {t_back - t_ready:+.2f} s after that; frames {rate:.1f}/s with the "
          f"longest gap {gap * 1e3:.0f} ms from kill to reconnect + 1.5 s; largest step "
          f"{outage_step:.2f} deg/frame in the outage ({music_step:.2f} with music), wrist "
          f"{outage_hop * 100:.2f} cm/frame ({music_hop * 100:.2f} with music); exit {exit_s:.2f} s; "
          f"a virtual input and output opened here in {reopen_s * 1e3:.0f} ms")
    assert t_back - t_ready < RECONNECT_S
    assert gap <= max(RESTART_GAP_S, reopen_s + MAX_GAP_S) and rate >= MIN_RATE * FPS
    assert rested < 0.5                                  # eased to the ready pose...
    limit = MotionParams.from_config(load_config()).wrist_speed_max / FPS
    assert outage_hop <= max(music_hop, limit)           # ...without a jump
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)       # (it died of SIGSEGV here)
    assert stats["thread_failures"] == 0
    assert stats["source"]["losses"] == 1 and stats["source"]["reconnects"] == 1
    assert err.count("is gone") == 1 and err.count("is back") == 1
    thru_before = [m.note for m in before_kill if m.type == "note_on"]
    thru_after = [m.note for m in after_restart if m.type == "note_on"]
    print(f"  MIDI thru: {thru_before} before the kill, {thru_after} after the restart")
    assert set(thru_after) <= {72, 74, 76, 77, 79} and (thru_after or xruns_after)
    assert_notes_arrived(osc, [60, 62, 64, 65, 67], xruns_before, "before the kill")
    assert_notes_arrived(osc, [72, 74, 76, 77, 79], xruns_after, "after the restart")
    # The note in flight loses its note_off with the server. At this look-ahead the
    # daemon follows live: its cue went out as the worker saw it begin, with the
    # duration it had sounded by then (the beat window on a quiet machine, more
    # when a busy loop kept the worker waiting), and the avatar played it before
    # the kill: not a cue made from the All Notes Off that the loss brings.
    assert 69 in received, "the note in flight was lost"
    assert received[69][2] < t_kill - t_in_flight


ORPHANS = """
import json, sys, time
from live.midi import ports
sink = ports.open_input(virtual_name="orphan-in", api="jack")
out = ports.open_output(sink.name, api="jack")
print("open", flush=True)
sys.stdin.readline()                      # meanwhile the server is killed and started again
fresh = ports.open_input(virtual_name="fresh", api="jack")
orphaned = [out.orphaned, sink.orphaned, fresh.orphaned]
t = time.perf_counter()
out.close()
sink.close()
took = time.perf_counter() - t
print(json.dumps({"orphaned": orphaned, "closed": [out.closed, sink.closed], "took_s": took}), flush=True)
fresh.close()
"""


@pytest.mark.jack
def test_ports_of_a_dead_jack_server_are_let_go_of(own_jack):
    """The port layer under a JACK restart: ports of the dead server are let go
    of, not closed. Closing them once the process had a client of the new server
    crashed libjack (SIGSEGV), and closing an output took a second with the GIL
    held; found through the daemon's MIDI thru (test above)."""
    child = subprocess.Popen([sys.executable, "-c", ORPHANS], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             cwd=Path(__file__).parent.parent)
    try:
        assert child.stdout.readline().strip() == "open", child.stderr.read()
        own_jack.proc.kill()
        own_jack.proc.wait(5)
        own_jack.proc = None
        time.sleep(0.5)
        own_jack.start()
        child.stdin.write("go\n")
        child.stdin.flush()
        report = json.loads(child.stdout.readline() or "{}")
        code = child.wait(20)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(5)
    print(f"\nports of a dead JACK server: {report}, exit {code}")
    assert code == 0                                  # -11 before
    assert report["orphaned"] == [True, True, False] and report["closed"] == [True, True]
    assert report["took_s"] < 0.5                     # 1.0 s for the output alone before


@pytest.mark.jack
def test_jack_probes_that_get_no_answer_leave_the_daemon_up(jack_server, spawn, tmp_path):
    """The daemon's jack_lsp answers until its virtual input is open, then never
    again, as jackd answers on a loaded machine ("NotifyAddClient new_client
    fails name = lsp"): it still opens its MIDI thru and runs on, its input
    listed, and stops cleanly. It took that for "no JACK server", quit its
    start-up and closed the input a test had just seen listed."""
    answered = 5        # until the virtual input is listed (live.midi.ports.open_input)
    calls = tmp_path / "lsp-calls"
    tool = tmp_path / "bin" / "jack_lsp"
    tool.parent.mkdir()
    real = shutil.which("jack_lsp")
    tool.write_text(f"""#!/bin/bash
echo x >> {calls}
if [ "$(wc -l < {calls})" -gt {answered} ]; then
  echo "Cannot open lsp client" >&2
  echo "Error: cannot connect to JACK, jack_client_open() failed, status = 0x21" >&2
  exit 1
fi
exec {real} "$@"
""")
    tool.chmod(0o755)
    with open_input(virtual_name=f"probe-sink-{os.getpid()}", api="jack") as sink:
        daemon = spawn("--virtual", "probe", *LIVE, "--no-control", "--midi-out", sink.name,
                       env={"PATH": f"{tool.parent}{os.pathsep}{os.environ['PATH']}"})
        port = daemon.wait_for_port(":probe")
        assert wait_for(lambda: "MIDI thru to" in daemon.stderr() or daemon.proc.poll() is not None,
                        30.0), daemon.stderr()
        assert daemon.proc.poll() is None, daemon.stderr()
        assert len(calls.read_text().split()) > answered      # its probes did fail
        assert port in jack_ports(), daemon.stderr()
        with open_output(port, api="jack", virtual=False) as out:
            play_notes(out, [60, 64, 67])
        assert wait_for(lambda: len(sink.queue) >= 6, LOOKAHEAD + 3.0), daemon.stderr()   # thru
        exit_s = daemon.stop(signal.SIGTERM)
    assert daemon.proc.returncode == 0, daemon.stderr()
    assert stopped_in_time(daemon, exit_s), exit_s


@pytest.mark.jack
def test_named_source_port_vanishes_and_returns(jack_server, spawn):
    """The daemon follows a port by name (``--port``); its owner closes it for
    2 s and opens it again: the daemon connects again within 2 s of its return
    (seen in ``jack_lsp -c``) and the notes played then arrive."""
    name = f"fault-src-{os.getpid()}"
    src = open_output(name, api="jack", virtual=True)
    synth = open_input(virtual_name=f"synth-{os.getpid()}-thru", api="jack")
    try:
        with KernelStampedRecorder() as vmc, KernelStampedRecorder() as osc:
            daemon = spawn("--port", name, *LIVE, "--follow", "score", "--vmc", f"127.0.0.1:{vmc.port}",
                           "--osc", f"127.0.0.1:{osc.port}", "--no-control", "--midi-out", synth.name)
            assert wait_for(lambda: jack_peers(src.name), 20.0), daemon.stderr()
            time.sleep(0.8)
            play_notes(src, [60, 62, 64, 65])
            src.send(mido.Message("note_on", channel=0, note=67, velocity=90))
            t_in_flight = time.perf_counter()
            time.sleep(0.3)
            xruns = jack_server.xruns()
            t_close = time.perf_counter()
            src.close()
            assert wait_for(lambda: port_ending(name) is None, 5.0)
            time.sleep(2.0)
            t_reopen = time.perf_counter()
            src = open_output(name, api="jack", virtual=True)
            t_open = time.perf_counter()
            connected = wait_for(lambda: jack_peers(src.name) and time.perf_counter(), 10.0, 0.05)
            assert connected, daemon.stderr()
            time.sleep(0.3)
            play_notes(src, [72, 74, 76, 77])
            time.sleep(LOOKAHEAD + 1.0)
            exit_s = daemon.stop()
            xruns = jack_server.xruns() - xruns
        thru = [(s.time, s.message) for s in synth.queue.drain()]
    finally:
        src.close()
        synth.close()
    stats = daemon.stats()
    err = no_traceback(daemon)
    times = frame_times(vmc.datagrams)
    rate, gap, _ = window(times, t_close - 0.5, connected + 1.0)
    received = {args[0]: args for args in notes_received(osc)}
    print(f"\nsource port gone for {t_reopen - t_close:.1f} s: reconnected {connected - t_open:.2f} s "
          f"after it was back; frames {rate:.1f}/s, longest gap {gap * 1e3:.0f} ms; "
          f"the note in flight lasted {received.get(67, (0, 0, float('nan')))[2]:.2f} s; exit {exit_s:.2f} s")
    assert connected - t_open < RECONNECT_S
    assert gap <= MAX_GAP_S and rate >= MIN_RATE * FPS
    assert stats["source"]["losses"] == 1 and stats["source"]["reconnects"] == 1
    assert err.count("is gone") == 1 and err.count("is back") == 1     # not a line per retry
    assert daemon.proc.returncode == 0 and stats["thread_failures"] == 0
    assert_notes_arrived(osc, [60, 62, 64, 65, 72, 74, 76, 77], xruns, "around the outage")
    assert 67 in received
    # the note in flight ends when the loss is seen (All Notes Off): its note-off will not come
    assert t_close - t_in_flight - 0.05 <= received[67][2] <= t_close - t_in_flight + RETRY_S + 0.1
    # the synth on MIDI thru: the note in flight is ended a look-ahead after the
    # loss (once what came before went out), not left on until the port returns
    ended = [t for t, m in thru if t_close < t < t_reopen
             and m.type in ("note_off", "note_on") and m.note == 67 and not getattr(m, "velocity", 0)]
    silenced = [t for t, m in thru if t_close < t < t_reopen and m.type == "control_change"
                and m.control == 123 and m.channel == 0]
    print(f"  MIDI thru: the note in flight ended {ended[0] - t_close:.2f} s after the loss" if ended
          else "  MIDI thru: the note in flight was not ended")
    assert ended and silenced and ended[0] - t_close < RECONNECT_S + LOOKAHEAD


# --- outputs -----------------------------------------------------------------------------

def test_no_vmc_receiver_listening(spawn):
    """VMC and plain OSC to ports nobody listens on (each send earns an ICMP
    port unreachable): frames are made at rate, the refusals are counted and
    logged once, and a receiver that appears later gets the stream at once."""
    vmc_port, osc_port = free_udp_port(), free_udp_port()
    daemon = spawn("demo", "--loop", "--lookahead", "1", "--fps", str(FPS), "--no-control",
                   "--vmc", f"127.0.0.1:{vmc_port}", "--osc", f"127.0.0.1:{osc_port}")
    time.sleep(5.0)
    with KernelStampedRecorder(vmc_port) as vmc:
        t_listen = time.perf_counter()
        time.sleep(2.5)
        t_end = time.perf_counter()
    exit_s = daemon.stop()
    stats = daemon.stats()
    err = no_traceback(daemon)
    sink = stats["performers"][0]["vmc"]
    rate, gap, _ = window(frame_times(vmc.datagrams), t_listen + 0.2, t_end)
    made = stats["frames"] / stats["elapsed_s"]
    print(f"\nno receiver: {stats['frames']} frames in {stats['elapsed_s']:.1f} s ({made:.1f}/s), "
          f"{sink['refused']} VMC and {stats['performers'][0]['osc']['refused']} OSC sends refused; "
          f"a receiver that came later got {rate:.1f} frames/s (longest gap {gap * 1e3:.0f} ms)")
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)
    assert stats["thread_failures"] == 0
    assert made >= 0.95 * FPS * (1 - 1.5 / stats["elapsed_s"])   # less the start-up
    # VMC: every frame; plain OSC: the cues of 7.5 s of the demo (some 60 notes, beats, sweeps)
    assert sink["refused"] > 100 and stats["performers"][0]["osc"]["refused"] > 50
    assert sink["submitted"] == sink["sent"] + sink["dropped"] and sink["errors"] == 0
    assert err.count("no receiver at") == 2                # once per sink, not per frame
    assert rate >= 0.97 * FPS and gap <= MAX_GAP_S


# --- load --------------------------------------------------------------------------------

@pytest.mark.jack
@pytest.mark.slow
def test_midi_flood(jack_server, spawn, tmp_path):
    """5000 messages/s for 40 s (note pairs and held notes on the melody channel
    and others, CCs, pitch bend, clock) into the daemon's virtual port, paced
    0.1 ms apart at the least: the frame rate holds, memory levels off once the
    plan history (performer.KEEP_PAST_S) is full, and every message is accounted for."""
    seconds, rate = 40.0, 5000.0
    with KernelStampedRecorder() as vmc:
        # the score planner: this is the input path and the frame clock under a flood
        # (live follow re-plans per note; its flood cost is measured in tests/test_follow.py)
        daemon = spawn("--virtual", "flood", *LIVE[:-4], "--lookahead", "1.0", "--follow", "score",
                       "--fps", str(FPS),
                       "--vmc", f"127.0.0.1:{vmc.port}", "--no-control")
        port = daemon.wait_for_port(":flood")
        time.sleep(1.0)
        pid = daemon.proc.pid
        samples: list[tuple[float, int]] = []
        done = threading.Event()

        def sample():
            while not done.wait(1.0):
                samples.append((time.perf_counter(), rss_kb(pid)))

        sampler = threading.Thread(target=sample, daemon=True)
        # jackd2's jack_midi_dump hears the same port as the daemon: what it got
        # is what JACK delivered, the yardstick for what the daemon received
        dump_name = f"lmdump{os.getpid()}"
        with open(tmp_path / "dump.txt", "w") as dump_file:
            dump = subprocess.Popen(["jack_midi_dump", dump_name], stdout=dump_file,
                                    stderr=subprocess.DEVNULL)
        sender = subprocess.Popen([sys.executable, "-m", "tests.support.midi_flood", f"flood-src-{os.getpid()}",
                                   "--virtual", "--seconds", str(seconds), "--rate", str(rate)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                  cwd=Path(__file__).parent.parent)
        try:
            assert wait_for(lambda: port_ending(f"{dump_name}:input"), 10.0)
            source = json.loads(sender.stdout.readline())["port"]
            for target in (port, f"{dump_name}:input"):
                subprocess.run(["jack_connect", source, target], check=True, timeout=10)
            xruns = jack_server.xruns()
            rss_before = rss_kb(pid)
            sampler.start()
            sender.stdin.write("go\n")
            sender.stdin.flush()
            sent = json.loads(sender.stdout.readline())
            assert sender.wait(10) == 0
            time.sleep(3.0)
        finally:
            if sender.poll() is None:
                sender.kill()
            dump.terminate()
            dump.wait(5)
        done.set()
        sampler.join(2.0)
        rss_after = rss_kb(pid)
        exit_s = daemon.stop()
        xruns = jack_server.xruns() - xruns
    heard = sum(1 for line in (tmp_path / "dump.txt").read_text().splitlines() if ":" in line)
    stats = daemon.stats()
    no_traceback(daemon)
    t0, t1 = sent["t0"], sent["t0"] + sent["elapsed_s"]
    fps, gap, _ = window(frame_times(vmc.datagrams), t0, t1)
    rss = {round(t - t0): kb for t, kb in samples}
    mb = lambda kb: kb / 1024   # noqa: E731
    late = [kb for t, kb in samples if t1 - 8.0 <= t <= t1]
    tail_growth = mb(late[-1] - late[0])
    lost = sent["sent"] - stats["messages"]
    tracker = stats["performers"][0]["tracker"]
    sink = stats["performers"][0]["vmc"]
    mix = kinds(flood_messages(sent["sent"]))
    melody_ons = mix[("note_on", MELODY)]
    ignored = sum(n for (kind, _), n in mix.items() if kind in ("control_change", "pitchwheel"))
    print(f"\nflood: {sent['sent']} messages at {sent['rate']:.0f}/s (min spacing "
          f"{sent['min_spacing_s'] * 1e6:.0f} us), {lost} lost in {xruns} JACK xrun lines; "
          f"jack_midi_dump heard {heard}, the daemon {stats['messages']}; "
          f"frames {fps:.2f}/s, longest gap {gap * 1e3:.0f} ms; input queue at most "
          f"{stats['input_queue_max']}; RSS {mb(rss_before):.1f} -> {mb(max(rss.values())):.1f} MB "
          f"(+{tail_growth:.2f} MB over the last 8 s), {mb(rss_after):.1f} MB 3 s after; "
          f"tracker {tracker}; segmenter {stats['performers'][0]['segmenter']}; "
          f"VMC dropped {sink['dropped']}; late frames {stats['late_frames']}, "
          f"worst {stats['worst_scheduling_error_ms']:.1f} ms")
    print(f"  RSS by second of the flood (kB): {rss}")
    # the sender is a Python process on the same cores: on a loaded machine it
    # reaches ~90% of its pace; what is tested is the daemon at the rate it met
    assert sent["rate"] >= 0.85 * rate and sent["send_failures"] == 0
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s) and stats["thread_failures"] == 0
    assert fps >= 0.97 * FPS and gap <= MAX_GAP_S
    # Memory: bounded by the plan history (performer.KEEP_PAST_S of plans behind the
    # render clock), which a flood fills at its own rate; level once it is full.
    assert mb(max(rss.values()) - rss_before) < 48
    assert tail_growth < 3.0
    assert mb(rss_after - late[-1]) < 1.0
    # Nothing unaccounted: everything JACK delivered was received, every melody
    # note_on became a note or a counted chord merge, CCs and bends were counted.
    # In a cycle JACK missed (an xrun: jackd without real-time priority on a busy
    # machine) it drops that cycle's MIDI or hands it over twice; a cycle holds
    # about 27 messages at 5000/s, so each xrun line may account for 30 either way.
    slack = 30 * xruns
    assert abs(lost) <= slack, f"{lost} lost with {xruns} JACK xrun lines"
    assert tracker["messages"] == stats["messages"]
    # (less what still sounds or waits out its beat window at the stop)
    assert melody_ons - slack - 20 <= tracker["notes"] + tracker["chord_merged"] <= melody_ons + slack
    assert ignored - slack <= tracker["ignored"] <= ignored + slack
    assert stats["input_queue_max"] < rate       # the worker never fell a second behind
    assert stats["input_callback_failures"] == 0


@pytest.mark.jack
def test_stuck_notes_are_closed_and_segments_still_come(jack_server, spawn, tmp_path):
    """Two note_ons that never get a note_off, with midi.max_note_s = 0.5: each
    is closed 0.5 s after its onset, and segments and notes keep coming."""
    config = tmp_path / "stuck.yaml"
    config.write_text("midi:\n  max_note_s: 0.5\n")
    with KernelStampedRecorder() as osc:
        daemon = spawn("--virtual", "stuck", *LIVE, "--follow", "score", "--no-vmc",
                       "--osc", f"127.0.0.1:{osc.port}",
                       "--no-control", "--config", str(config))
        port = daemon.wait_for_port(":stuck")
        time.sleep(0.5)
        xruns = jack_server.xruns()
        with open_output(port, api="jack", virtual=False) as out:
            for pitch in (64, 66):
                out.send(mido.Message("note_on", channel=0, note=pitch, velocity=90))
                time.sleep(1.5)
            t_normal = time.perf_counter()
            play_notes(out, [67, 69, 71, 72, 74])
        time.sleep(LOOKAHEAD + 1.5)
        exit_s = daemon.stop()
        xruns = jack_server.xruns() - xruns
    stats = daemon.stats()
    no_traceback(daemon)
    tracker = stats["performers"][0]["tracker"]
    received = {args[0]: args for args in notes_received(osc)}
    segments = osc_events(osc.datagrams, "/live/segment")
    print(f"\nstuck notes: {tracker['stuck_closed']} closed at "
          f"{[round(received[p][2], 3) for p in (64, 66) if p in received]} s; "
          f"{len(segments)} segments; exit {exit_s:.2f} s")
    assert tracker["stuck_closed"] == 2
    assert received[64][2] == pytest.approx(0.5, abs=0.01)
    assert received[66][2] == pytest.approx(0.5, abs=0.01)
    assert_notes_arrived(osc, [67, 69, 71, 72], xruns, "after the stuck notes")
    assert len(segments) >= 2 and segments[-1][0] > t_normal + LOOKAHEAD
    assert daemon.proc.returncode == 0 and stats["thread_failures"] == 0


# --- stopping ----------------------------------------------------------------------------

@pytest.mark.jack
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signal_stops_cleanly(jack_server, spawn, sig):
    """A signal while notes sound and the avatar moves: exit 0 within 1 s, the
    last VMC frame is the ready pose, the synth on MIDI thru is told to stop
    every note, and the daemon's ports are gone from JACK."""
    tag = f"{signal.Signals(sig).name.lower()}{os.getpid()}"
    synth = open_input(virtual_name=f"synth-{tag}", api="jack")   # a test-owned synth
    try:
        ports_before = jack_ports()
        with KernelStampedRecorder() as vmc:
            daemon = spawn("--virtual", tag, *LIVE, "--vmc", f"127.0.0.1:{vmc.port}",
                           "--midi-out", synth.name, "--no-control")
            port = daemon.wait_for_port(f":{tag}")
            assert wait_for(lambda: jack_peers(synth.name), 5.0)
            time.sleep(0.5)
            with open_output(port, api="jack", virtual=False) as out:
                play_notes(out, [60, 64, 67, 72, 71, 69], on_s=0.1, off_s=0.02)
                out.send(mido.Message("note_on", channel=0, note=76, velocity=90))
                out.send(mido.Message("note_on", channel=3, note=50, velocity=90))
                time.sleep(LOOKAHEAD + 0.3)        # thru has forwarded them; they sound
                exit_s = daemon.stop(sig)
        ports_after = wait_for(lambda: (p := jack_ports()) == ports_before and p, 3.0) or jack_ports()
        got = [s.message for s in synth.queue.drain()]
    finally:
        synth.close()
    err = no_traceback(daemon)
    frames = poses(vmc.datagrams)
    ready, last = frames[0][1], frames[-1][1]
    moving = max(rotation_gap_deg(b, ready) for _, b in frames[-30:-1])
    after_stop = got[max(i for i, m in enumerate(got) if m.type == "note_on") + 1:]
    cc123 = {m.channel for m in after_stop if m.type == "control_change" and m.control == 123}
    cc64 = {m.channel for m in after_stop if m.type == "control_change" and m.control == 64 and m.value == 0}
    offs = {(m.channel, m.note) for m in after_stop if m.type == "note_off"
            or (m.type == "note_on" and m.velocity == 0)}
    print(f"\n{signal.Signals(sig).name}: exit {daemon.proc.returncode} in {exit_s:.3f} s; last frame "
          f"{rotation_gap_deg(last, ready):.3f} deg from the ready pose (the avatar was up to "
          f"{moving:.1f} deg away just before); thru sent {len(after_stop)} messages at stop: "
          f"note-offs {sorted(offs)}, All Notes Off on {len(cc123)} channels")
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)
    assert rotation_gap_deg(last, ready) < 0.5
    assert {(0, 76), (3, 50)} <= offs
    assert cc123 == set(range(16)) and cc64 == set(range(16))
    assert ports_after == ports_before, f"left behind: {ports_after - ports_before}"
    assert "send failed" not in err and "release failed" not in err


# --- the control surface -----------------------------------------------------------------

def osc_message(address, *args):
    builder = OscMessageBuilder(address)
    for arg in args:
        builder.add_arg(arg)
    return builder.build().dgram


def raw_message(address: bytes, tags: bytes, payload: bytes = b"") -> bytes:
    pad = lambda b: b + b"\0" * (4 - len(b) % 4)   # noqa: E731 - OSC strings: NUL, then to 4 bytes
    return pad(address) + pad(tags) + payload


def raw_bundle(timetag: int, *elements: bytes) -> bytes:
    body = b"".join(struct.pack(">i", len(e)) + e for e in elements)
    return b"#bundle\0" + struct.pack(">Q", timetag) + body


def bad_control_packets(seed: int = 6) -> list[tuple[str, bytes]]:
    """(class, datagram) of control packets that must change nothing."""
    rng = random.Random(seed)
    valid = osc_message("/live/param/l1", 0.3)
    cases: list[tuple[str, bytes]] = []
    for args in (("big",), (0.3, 0.4), (), (b"\x01\x02",), (True,), (False,)):
        cases.append(("wrong type", osc_message("/live/param/l1", *args)))
    cases += [("wrong type", osc_message("/live/preset", 3)),
              ("wrong type", osc_message("/live/preset")),
              ("wrong type", raw_message(b"/live/param/l1", b",N"))]
    for address in ("/live/params/l1", "/live/foo", "/other/param/l1", "/live/param/",
                    "/live/param/a/b", "/LIVE/param/l1", "/live/preset/x", "/live", "/"):
        cases.append(("unknown address", osc_message(address, 0.5)))
    for size in (2049, 4000, 9000, 60000):
        cases.append(("oversized", osc_message("/live/param/l1", b"\0" * size)))
    while len(cases) < 60:
        junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 600)))
        if junk[:1] not in (b"/", b"#"):
            cases.append(("garbage", junk))
    cases += [("garbage", valid[:k]) for k in (1, 5, 13, 17)]                 # truncated
    cases += [("garbage", raw_message(b"/live/param/l1", b",X", b"\0" * 4)),  # unknown type tag
              ("garbage", raw_bundle(1, struct.pack(">i", -8) + valid)),     # negative element size
              ("garbage", b"#bundle\0" + struct.pack(">Qi", 1, 4000) + valid),  # element past the end
              ("garbage", b"#bundle\0\0\0")]
    far = int((time.time() + 2_208_988_800 + 365 * 86400) * 2**32)     # NTP time, a year on
    for timetag in (far, 0xFFFFFFFF_00000000):
        cases.append(("future bundle", raw_bundle(timetag, osc_message("/live/nowhere", 1.0))))
        cases.append(("future bundle", raw_bundle(timetag, osc_message("/live/param/l1", "x"))))
    return cases


class Control:
    """A UDP sender to the daemon's control port, paced so loopback drops nothing."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.address = ("127.0.0.1", port)

    def send(self, data: bytes, gap_s: float = 0.0005) -> None:
        self.sock.sendto(data, self.address)
        time.sleep(gap_s)

    def close(self) -> None:
        self.sock.close()


WARNING_LINES = re.compile(r"malformed control packet|needs one|unknown control address|"
                           r"names no parameter|control packet of \d+ bytes")


def test_malformed_control_packets_are_ignored(spawn):
    """2.5 s of malformed control packets (wrong types, unknown addresses,
    oversized, garbage, future-timetagged bundles), then valid ones: the bad
    change nothing and earn a few rate-limited warning lines, the valid are
    applied, and the frames do not notice."""
    port = free_udp_port()
    cases = bad_control_packets()
    with KernelStampedRecorder() as vmc:
        daemon = spawn("demo", "--loop", "--lookahead", "1", "--fps", str(FPS),
                       "--vmc", f"127.0.0.1:{vmc.port}", "--control", f"127.0.0.1:{port}")
        assert wait_for(lambda: (("127.0.0.1", port) in udp_bindings(daemon.proc.pid)), 20.0)
        time.sleep(1.0)
        control = Control(port)
        t0 = time.perf_counter()
        sent = 0
        while time.perf_counter() - t0 < 2.5:
            for _, data in cases:
                control.send(data)
                sent += 1
        t1 = time.perf_counter()
        time.sleep(0.5)
        tomorrow = int((time.time() + 2_208_988_800 + 86400) * 2**32)   # NTP time
        # a bundle due tomorrow is applied on arrival: never waited for, never held
        valid = [osc_message("/live/param/l1", 0.3), osc_message("/live/param/w2", 2.0),
                 osc_message("/live/param/segment.ideal_duration", 12), osc_message("/live/preset", "jazz"),
                 raw_bundle(tomorrow, osc_message("/live/param/nod_deg", 4.0))]
        for data in valid:
            control.send(data, 0.05)
        control.send(osc_message("/live/param/l1", 5.0), 0.05)      # well formed, out of range
        control.close()
        time.sleep(1.0)
        exit_s = daemon.stop()
    stats = daemon.stats()
    err = no_traceback(daemon)
    lines = [ln for ln in err.splitlines() if WARNING_LINES.search(ln)]
    counts = stats["control"]["warnings"]
    fps, gap, _ = window(frame_times(vmc.datagrams), t0, t1)
    by_class: dict[str, int] = {}
    for kind, _ in cases:
        by_class[kind] = by_class.get(kind, 0) + sent // len(cases)
    print(f"\nmalformed control: {sent} bad packets in {t1 - t0:.1f} s ({by_class}), "
          f"{len(lines)} warning lines; daemon counted {counts}; then {len(valid)} valid "
          f"({stats['changes']} applied) and 1 out of range ({stats['refused_changes']} refused); "
          f"frames {fps:.1f}/s, longest gap {gap * 1e3:.0f} ms")
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s) and stats["thread_failures"] == 0
    assert sum(counts.values()) == sent                         # each one seen and refused
    assert stats["changes"] == len(valid) and stats["refused_changes"] == 1
    assert stats["control"]["accepted"] == len(valid) + 1
    assert 0 < len(lines) <= 4 * 3                               # a kind at most every 2 s
    assert any("more like it" in ln for ln in lines)
    assert fps >= 0.97 * FPS and gap <= MAX_GAP_S


def test_control_binds_loopback_unless_told(spawn):
    """The control listener binds 127.0.0.1 by default (live.control) and with
    ``--control :PORT``; only an explicit ``--control 0.0.0.0:PORT`` opens it wider."""
    assert wait_for(lambda: _port_free(9000), 20.0), "127.0.0.1:9000 stays busy: the default cannot be checked"
    loopback, wide = free_udp_port(), free_udp_port()
    quiet = ("demo", "--loop", "--no-vmc", "--lookahead", "1")
    daemons = {"default": spawn(*quiet),
               ":PORT": spawn(*quiet, "--control", f":{loopback}"),
               "0.0.0.0": spawn(*quiet, "--control", f"0.0.0.0:{wide}")}
    bound = {k: wait_for(lambda d=d: udp_bindings(d.proc.pid), 20.0) for k, d in daemons.items()}
    ss = subprocess.run(["ss", "-uln"], capture_output=True, text=True).stdout
    for daemon in daemons.values():
        assert stopped_in_time(daemon, daemon.stop()) and daemon.proc.returncode == 0
    print(f"\ncontrol bindings: {bound}")
    assert bound["default"] == [("127.0.0.1", 9000)]
    assert bound[":PORT"] == [("127.0.0.1", loopback)]
    assert bound["0.0.0.0"] == [("0.0.0.0", wide)]
    assert f"127.0.0.1:{loopback} " in ss and f"0.0.0.0:{wide} " in ss   # ss agrees


def _port_free(port):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def test_no_control_message_names_a_file_path_or_code(spawn, tmp_path):
    """Control messages that name files (canaries watched with inotify and a
    FIFO no one may open), paths, hosts, ports and code: none is opened, run or
    changed; the daemon keeps its outputs and then takes a valid change."""
    canary = tmp_path / "canary"
    canary.mkdir()
    for name in ("preset.yaml", "evil.py", "song.mid", "passwd"):
        (canary / name).write_text("motion:\n  l1: 0.9\n" if name.endswith(".yaml") else "x\n")
    fifo = canary / "fifo.yaml"
    os.mkfifo(fifo)
    touched = tmp_path / "pwned"
    code = f"__import__('os').system('touch {touched}')"
    control_port = free_udp_port()
    files = [str(canary / n) for n in ("preset.yaml", "evil.py", "song.mid", "passwd", "fifo.yaml")]
    attempts = [osc_message("/live/preset", f) for f in files]
    attempts += [osc_message("/live/preset", p) for p in (
        "preset.yaml", "../canary/preset", f"file://{files[0]}", code, f"$(touch {touched})",
        f"`touch {touched}`", f"!!python/object/apply:os.system ['touch {touched}']")]
    attempts += [osc_message("/live/param/../../etc", "passwd"), osc_message("/live/param/../../etc", 1.0),
                 osc_message(f"/live/param/{files[0]}", 1.0), osc_message("/live/param/" + code, 1.0),
                 osc_message("/live/param/..", 1.0), osc_message("/live/param/motion.preset", files[0]),
                 osc_message("/live/param/motion.preset", 1.0)]
    for key, value in (("vmc.host", "10.0.0.1"), ("vmc.port", 9), ("live.control", "0.0.0.0:9000"),
                       ("live.control", 1.0), ("live.input", "x"), ("live.api", "alsa"),
                       ("thru.port", "synth"), ("osc.host", "10.0.0.1"), ("osc.port", 1.0),
                       ("view.screenshot_dir", str(canary)), ("midi.melody_channel", 3),
                       ("live.fps", 1.0), ("live.lookahead_s", 0.0), ("vmc.enabled", 0)):
        attempts.append(osc_message(f"/live/param/{key}", value))
    watch = Inotify(canary)
    try:
        with KernelStampedRecorder() as vmc:
            daemon = spawn("demo", "--loop", "--lookahead", "1", "--vmc", f"127.0.0.1:{vmc.port}",
                           "--control", f"127.0.0.1:{control_port}")
            assert wait_for(lambda: udp_bindings(daemon.proc.pid), 20.0)
            watch.events()
            control = Control(control_port)
            for data in attempts:
                control.send(data, 0.02)
            time.sleep(0.5)
            opened = watch.events()
            with pytest.raises(OSError) as no_reader:   # nobody has the FIFO open for reading
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
            control.send(osc_message("/live/param/l1", 0.31), 0.05)   # and it still listens
            control.close()
            t_check = time.perf_counter()
            time.sleep(1.0)
            bindings = udp_bindings(daemon.proc.pid)
            exit_s = daemon.stop()
    finally:
        watch.close()
    stats = daemon.stats()
    err = no_traceback(daemon)
    fps, _, _ = window(frame_times(vmc.datagrams), t_check, t_check + 0.9)
    refusals = [ln for ln in err.splitlines() if "refused" in ln or "cannot change" in ln]
    print(f"\nno files, paths or code: {len(attempts)} attempts, {len(opened)} file events in the "
          f"canary directory, {stats['changes']} change applied (the valid one), "
          f"{stats['refused_changes']} refused, {sum(stats['control']['warnings'].values())} "
          f"dropped by the parser; still bound to {bindings}, VMC {fps:.0f} frames/s")
    assert opened == [], opened
    assert no_reader.value.errno == errno.ENXIO
    assert not touched.exists()
    assert stats["changes"] == 1                                # only the last, valid one
    assert stats["refused_changes"] + sum(stats["control"]["warnings"].values()) == len(attempts)
    assert bindings == [("127.0.0.1", control_port)]
    assert fps >= 0.9 * FPS                                     # VMC still goes where it went
    assert any("cannot change while running" in ln for ln in refusals)
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)


def out_of_range(spec) -> list:
    """Values each live parameter must refuse (NaN and infinities for all)."""
    bad: list = [math.nan, math.inf, -math.inf]
    if isinstance(spec, (Float, OptionalFloat, FloatList)):
        bad += [spec.lo - 1.0, spec.hi + 1.0, spec.lo - 1e-3, spec.hi + 1e-3]
    elif isinstance(spec, Int):
        bad += [spec.lo - 1, spec.hi + 1, spec.lo + 0.5]
    return bad


def test_every_live_parameter_has_bounds_and_refuses_values_outside(spawn):
    """Every parameter a control message may change has numeric or choice
    bounds; values outside them (and NaN, infinities, non-integers for
    integers) are refused with the bounds in the log, and change nothing."""
    keys = live_keys()
    for key in keys:
        spec = SCHEMA[key]
        assert isinstance(spec, (Float, Int, FloatList, OptionalFloat, Choice, Bool)), (key, spec)
        if isinstance(spec, (Float, Int, FloatList, OptionalFloat)):
            assert math.isfinite(spec.lo) and math.isfinite(spec.hi) and spec.lo < spec.hi, key
    packets = []
    for key in keys:
        names = [f"w{k}" for k in range(1, 5)] if key == "segment.weights" else [key]
        for name in names:
            packets += [(key, name, osc_message(f"/live/param/{name}", v)) for v in out_of_range(SCHEMA[key])]
    packets.append(("segment.weights", "segment.weights", osc_message("/live/param/segment.weights", 1.0)))
    packets.append(("segment.min_notes", "segment.min_notes",        # in its own bounds, not with max_notes
                    osc_message("/live/param/segment.min_notes", 30)))
    control_port = free_udp_port()
    daemon = spawn("demo", "--loop", "--no-vmc", "--lookahead", "1", "--control", f"127.0.0.1:{control_port}")
    assert wait_for(lambda: udp_bindings(daemon.proc.pid), 20.0)
    control = Control(control_port)
    for _, _, data in packets:
        control.send(data, 0.003)
    control.send(osc_message("/live/param/motion.l1", 0.5), 0.05)   # in range: applied
    control.close()
    time.sleep(1.0)
    exit_s = daemon.stop()
    stats = daemon.stats()
    err = no_traceback(daemon)
    refusals = [ln for ln in err.splitlines() if "refused:" in ln]
    print(f"\nbounds: {len(keys)} live parameters, {len(packets)} out-of-range values sent, "
          f"{stats['refused_changes']} refused, {stats['changes']} applied (the one in range)")
    assert stats["refused_changes"] == len(packets) and stats["changes"] == 1
    assert len(refusals) == len(packets)
    for (key, name, _), line in zip(packets, refusals, strict=True):
        spec = SCHEMA[key]
        assert name in line, (name, line)
        if isinstance(spec, (Float, Int, FloatList, OptionalFloat)) and key != "segment.min_notes":
            assert f"[{spec.lo}, {spec.hi}]" in line, line
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)


# --- configuration -----------------------------------------------------------------------

BAD_CONFIGS = {
    "out of range": ("segment:\n  max_notes: 500\n", ["segment.max_notes", "[1, 64]"]),
    "wrong type": ("motion:\n  l1: big\n", ["motion.l1", "[0.0, 1.0]"]),
    "unknown key": ("midi:\n  max_note: 3\n", ["midi.max_note", "midi.max_note_s", "[0.5, 120.0]"]),
    "unknown section": ("moton:\n  l1: 0.3\n", ["moton", "motion"]),
    "bad choice": ("osc:\n  rotation: sideways\n", ["osc.rotation", "quat, euler, both"]),
    "bad channel": ("midi:\n  melody_channel: 17\n", ["midi.melody_channel", "1-16"]),
    "cross check": ("segment:\n  min_notes: 30\n", ["segment.min_notes", "segment.max_notes"]),
    "broken yaml": ("midi: [1,\n", ["line 2"]),
    "not a mapping": ("- 1\n- 2\n", ["top level", "mapping"]),
    "section not a mapping": ("midi: 3\n", ["midi", "mapping"]),
    "bad cc map": ("cc_map:\n  - {cc: 300, param: l1}\n", ["cc_map[0].cc", "[0, 127]"]),
    "bad endpoint": ("live:\n  control: nowhere\n", ["live.control", "HOST:PORT"]),
}


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
def test_a_bad_config_file_is_one_line_and_exit_2(case, tmp_path):
    text, needles = BAD_CONFIGS[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    # (the control endpoint is only read when there is a control listener)
    quiet = [] if case == "bad endpoint" else ["--no-control"]
    done = subprocess.run([sys.executable, "-m", "live", "run", "--headless", "--no-vmc", *quiet,
                           "--config", str(path), "demo"], capture_output=True, text=True, timeout=30)
    lines = done.stderr.strip().splitlines()
    print(f"\n{case}: {done.stderr.strip()}")
    assert done.returncode == 2
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith("live-motion: error: ")
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.mark.jack
def test_config_edited_bad_while_running_is_refused_then_a_good_edit_applies(jack_server, spawn, tmp_path):
    """The config file is edited while the daemon runs: twice into something
    bad (a value out of bounds, then broken YAML), each refused in one line
    with the old config kept; then into a good one, which applies. Seen from
    outside by stuck notes: midi.max_note_s closes them at the old 1 s, then
    at the new 0.5 s."""
    path = tmp_path / "live.yaml"

    def edit(text):   # whole files replaced at once, as editors save them
        part = tmp_path / "live.yaml.part"
        part.write_text(text)
        os.replace(part, path)
        time.sleep(2.5)                      # the daemon looks at the file's mtime once a second

    path.write_text("midi:\n  max_note_s: 1.0\n")
    with KernelStampedRecorder() as osc:
        daemon = spawn("--virtual", "reload", *LIVE, "--follow", "score", "--no-vmc",
                       "--osc", f"127.0.0.1:{osc.port}",
                       "--no-control", "--config", str(path))
        port = daemon.wait_for_port(":reload")
        time.sleep(0.5)
        xruns = jack_server.xruns()
        with open_output(port, api="jack", virtual=False) as out:
            edit("midi:\n  max_note_s: 0.5\n  chord_window_s: 5\n")   # out of bounds: all refused
            edit("midi:\n  max_note_s: [0.5\n")                       # not YAML
            out.send(mido.Message("note_on", channel=0, note=60, velocity=90))   # closed after 1 s
            time.sleep(2.0)
            edit("midi:\n  max_note_s: 0.5\n")                        # good
            out.send(mido.Message("note_on", channel=0, note=62, velocity=90))   # closed after 0.5 s
            time.sleep(1.5)
            play_notes(out, [64, 65])
        time.sleep(LOOKAHEAD + 1.5)
        exit_s = daemon.stop()
        xruns = jack_server.xruns() - xruns
    stats = daemon.stats()
    err = no_traceback(daemon)
    refused = [ln for ln in err.splitlines() if "config not reloaded" in ln]
    reloaded = [ln for ln in err.splitlines() if "config reloaded" in ln]
    received = {args[0]: args for args in notes_received(osc)}
    print(f"\nconfig edits: refused {refused}; reloaded {reloaded}; stuck notes held "
          f"{[round(received[p][2], 3) for p in (60, 62) if p in received]} s")
    assert len(refused) == 2 and len(reloaded) == 1
    assert "midi.chord_window_s" in refused[0] and "[0.0, 0.2]" in refused[0]
    assert "line" in refused[1]
    assert stats["config_reloads"] == 1 and stats["refused_changes"] == 2
    if xruns == 0 or (60 in received and 62 in received):
        assert received[60][2] == pytest.approx(1.0, abs=0.01)     # the old config ruled
        assert received[62][2] == pytest.approx(0.5, abs=0.01)     # the new one does
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s)
