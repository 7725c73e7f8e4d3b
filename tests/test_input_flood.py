"""The input under a flood: 5000 messages/s for 30 s into a port that our
input and jackd2's ``jack_midi_dump`` read at once, on a loaded machine (a
CPU burner on the second core, and a Python thread of this process always
wanting the GIL, as the daemon's worker and frame clock do). What the dump
heard is what JACK delivered: our input must have the same messages, but in
a cycle JACK logged it late for, and be late no more often than the dump. (With a Python callback in JACK's process thread, as before, the
input was late for 1300-odd cycles, waiting for the GIL, and missed 6-12% of
this flood where the dump missed none; live.midi.ports polls rtmidi's ring
instead.)"""
from __future__ import annotations

import contextlib
import ctypes
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from live.midi.ports import open_input
from tests.support.jack import JackServer, wait_until
from tests.support.midi_flood import flood_messages

SECONDS, RATE = 30.0, 5000.0
PER_CYCLE = 30        # messages in a JACK cycle at RATE (256 frames at 48 kHz: 27), and some
ROOT = Path(__file__).parent.parent


def _burner_setup() -> None:
    """In the burner before exec: the last core, and SIGKILL when the test dies."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    cores = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cores[-1]})


def _realtime() -> None:
    """In the sender and the dump before exec: real-time priority (below
    JACK's), so that the load slows neither the flood's pacing (a keyboard's
    is not slowed by the computer) nor the thread that empties the dump's
    ring of 512 messages, which otherwise overflows and makes a poor yardstick."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))   # JACK: 10, its clients 5


@contextlib.contextmanager
def cpu_burner() -> Iterator[None]:
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"], preexec_fn=_burner_setup)
    try:
        yield
    finally:
        proc.kill()
        proc.wait(5)


@contextlib.contextmanager
def gil_hog() -> Iterator[None]:
    """A thread of this process busy in pure Python (it holds the GIL but for
    the switch interval, the daemon's while its frame thread waits)."""
    from live.runtime.frame_clock import WAKE_SWITCH_S

    stop = threading.Event()
    saved = sys.getswitchinterval()
    sys.setswitchinterval(WAKE_SWITCH_S)

    def spin() -> None:
        while not stop.is_set():
            sum(i * i for i in range(2000))

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(2.0)
        sys.setswitchinterval(saved)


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


class Worker:
    """What the daemon's worker does with an input's queue: take each batch as
    it comes (``get``, then ``drain``), keeping each message's stamp and bytes
    and how long after its stamp it was taken."""

    def __init__(self, queue) -> None:
        self.queue = queue
        self.items: list[tuple[float, tuple[int, ...]]] = []
        self.delays: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            first = self.queue.get(timeout=0.05)
            if first is None:
                continue
            batch = (first, *self.queue.drain())
            now = time.perf_counter()
            for item in batch:
                self.delays.append(now - item.time)
                self.items.append((item.time, tuple(item.message.bytes())))

    def __enter__(self) -> Worker:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(2.0)


def settled(counts, quiet_s: float = 1.0, timeout: float = 30.0) -> bool:
    """Wait until ``counts()`` has not changed for ``quiet_s`` (the input has
    delivered its backlog: a starved process falls behind, it must not lose)."""
    end = time.monotonic() + timeout
    last, since = counts(), time.monotonic()
    while time.monotonic() < end:
        time.sleep(0.1)
        now = counts()
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return True
    return False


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
                                    preexec_fn=_realtime)
        sender = subprocess.Popen([sys.executable, "-m", "tests.support.midi_flood", f"flood-out-{tag}",
                                   "--virtual", "--seconds", str(SECONDS), "--rate", str(RATE)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT,
                                  preexec_fn=_realtime)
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
    # twice, another missed). Ours must be as punctual as the dump, a C client
    # (with a Python callback it was late for 1300-odd cycles where the dump
    # was for a few), and miss nothing of what the dump heard but in a cycle
    # JACK saw it late for: nothing at all when it saw none.
    assert late[client] <= 2 * late[dump_name] + 10
    missed = sum((Counter(heard) - Counter(ours)).values())
    assert missed <= PER_CYCLE * late[client], f"{missed} of the dump's messages missed"
    if late[client] == 0:
        assert Counter(ours) == Counter(heard)
