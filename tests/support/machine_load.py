"""Load for tests that must hold up on a busy machine: a process that burns the
last core, a thread that always wants the interpreter (as the daemon's worker
does), real-time priority for a test's own yardsticks; and what the daemon's
worker does with an input's queue."""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator


def burner_child() -> None:
    """In the burner before exec: the last core, and SIGKILL when the test dies."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    cores = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cores[-1]})


def realtime_child() -> None:
    """In the sender and the dump before exec: real-time priority (below
    JACK's), so that the load slows neither the flood's pacing (a keyboard's
    is not slowed by the computer) nor the thread that empties the dump's
    ring of 512 messages, which otherwise overflows and makes a poor yardstick."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))   # JACK: 10, its clients 5


@contextlib.contextmanager
def cpu_burner() -> Iterator[None]:
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"], preexec_fn=burner_child)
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


@contextlib.contextmanager
def realtime_thread(priority: int = 1) -> Iterator[None]:
    """The calling thread at real-time priority (below JACK's) while inside, where
    the machine grants it: a test's player keeps its pacing on a loaded machine,
    as a keyboard is not slowed by the computer."""
    saved = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError):
        saved = None
    try:
        yield
    finally:
        if saved is not None:
            os.sched_setscheduler(0, saved[0], saved[1])
