"""The input under a flood: 5000 messages/s for 30 s into a port that our
input and jackd2's ``jack_midi_dump`` read at once, on a loaded machine (a
CPU burner on the second core, and a Python thread of this process always
wanting the GIL, as the daemon's worker and frame clock do). What the dump
heard is what JACK delivered: our input must have the same messages, but in
a cycle JACK logged it late for, and be late no more often than the dump. (With a Python callback in JACK's process thread, as before, the
input was late for 1300-odd cycles, waiting for the GIL, and missed 6-12% of
this flood where the dump missed none; live.midi.polled_input polls rtmidi's ring
instead.)"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from live.midi.polled_input import open_input
from tests.support.jack import JackServer, wait_until
from tests.support.machine_load import Worker, cpu_burner, gil_hog, realtime_child, settled
from tests.support.midi_flood import flood_messages

pytestmark = pytest.mark.realtime

SECONDS, RATE = 30.0, 5000.0
PER_CYCLE = 30        # messages in a JACK cycle at RATE (256 frames at 48 kHz: 27), and some
ROOT = Path(__file__).parent.parent


def dumped(text: str) -> list[tuple[int, ...]]:
    """The messages in ``jack_midi_dump``'s output, one a line: the frame in
    the cycle, then the bytes in hex and what they mean
    (``   0: 90 30 49 note on  (channel  0): pitch  48, velocity  73``)."""
    out = []
    for line in text.splitlines():
        if ":" not in line:
            continue
        data = []
        for field in line.split(":", 1)[1].split():
            if len(field) != 2 or any(c not in "0123456789abcdef" for c in field):
                break
            data.append(int(field, 16))
        out.append(tuple(data))
    return out


def jack_ports() -> list[str]:
    done = subprocess.run(["jack_lsp"], capture_output=True, text=True, timeout=10)
    return done.stdout.split()


@pytest.fixture
def rt_jack(monkeypatch) -> Iterator[JackServer]:
    """A private JACK server of its own, with real-time priority as on a
    musician's machine: the load must not make JACK itself miss cycles (it
    then drops their MIDI for every client), only a client that is late."""
    with JackServer(realtime=True) as server:
        monkeypatch.setenv("JACK_DEFAULT_SERVER", server.name)
        yield server


@pytest.mark.jack
@pytest.mark.slow
def test_flood_loses_nothing_jack_delivered(rt_jack, tmp_path):
    tag = f"{os.getpid()}"
    dump_name = f"lmdump-in{tag}"
    xruns = rt_jack.xruns()
    with open_input(virtual_name=f"flood-in-{tag}", api="jack") as inp, Worker(inp.queue) as worker, \
            cpu_burner(), gil_hog():
        with open(tmp_path / "dump.txt", "w") as dump_out, open(tmp_path / "dump.err", "w") as dump_err:
            dump = subprocess.Popen(["jack_midi_dump", dump_name], stdout=dump_out, stderr=dump_err,
                                    preexec_fn=realtime_child)
        sender = subprocess.Popen([sys.executable, "-m", "tests.support.midi_flood", f"flood-out-{tag}",
                                   "--virtual", "--seconds", str(SECONDS), "--rate", str(RATE)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT,
                                  preexec_fn=realtime_child)
        try:
            assert wait_until(lambda: f"{dump_name}:input" in jack_ports(), timeout=10.0)
            source = json.loads(sender.stdout.readline())["port"]
            for target in (inp.name, f"{dump_name}:input"):
                subprocess.run(["jack_connect", source, target], check=True, timeout=10)
            sender.stdin.write("go\n")
            sender.stdin.flush()
            sent = json.loads(sender.stdout.readline())
            assert sender.wait(10) == 0
            behind = sent["sent"] - len(worker.items)
            assert settled(lambda: len(worker.items))
        finally:
            if sender.poll() is None:
                sender.kill()
            dump.terminate()
            dump.wait(5)
        client = inp.name.split(":")[0]
    xruns = rt_jack.xruns() - xruns
    log = rt_jack.log_path.read_text(errors="replace")
    late = {who: log.count(f"client = {who} was not finished") for who in (client, dump_name)}
    heard = dumped((tmp_path / "dump.txt").read_text())
    ours = [data for _, data in worker.items]
    mix = [tuple(m.bytes()) for m in flood_messages(sent["sent"])]
    delays = sorted(worker.delays)
    (tmp_path / "ours.json").write_text(json.dumps(ours))      # for a failure's post-mortem
    print(f"\ninput flood: {sent['sent']} sent at {sent['rate']:.0f}/s; jack_midi_dump heard "
          f"{len(heard)}, our input {len(ours)} ({behind} still to come when the flood ended); "
          f"{xruns} JACK xrun lines, cycles JACK saw late {late}; from stamp to worker: median "
          f"{delays[len(delays) // 2] * 1e3:.2f} ms, p99 {delays[len(delays) * 99 // 100] * 1e3:.1f} ms; "
          f"dump's errors: {(tmp_path / 'dump.err').read_text().strip()[:200]!r}")
    assert sent["rate"] >= 0.97 * RATE and sent["send_failures"] == 0
    assert heard[:1] == mix[:1] and set(heard) <= set(mix)   # the dump is parsed right
    assert len(heard) >= 0.99 * sent["sent"]          # the dump is a working yardstick
    # JACK logs each cycle a client was late for; a late reader may miss that
    # cycle's MIDI, or read it after the sender has begun the next (a message
    # twice, another missed). With a Python callback ours was late for 1300-odd
    # of the flood's ~5600 cycles; polling, it is late for a handful on a quiet
    # machine and 14 on a loaded CI one, where the dump (a C client) was late
    # for 1. So: late for under 1% of the cycles, and missing nothing of what
    # the dump heard but in a cycle JACK saw it late for (nothing at all when
    # it saw none).
    cycles = SECONDS / rt_jack.period_s
    assert late[client] <= max(2 * late[dump_name] + 10, 0.01 * cycles), \
        f"late for {late[client]} of {cycles:.0f} cycles"
    missed = sum((Counter(heard) - Counter(ours)).values())
    assert missed <= PER_CYCLE * late[client], f"{missed} of the dump's messages missed"
    if late[client] == 0:
        assert Counter(ours) == Counter(heard)
