"""The frame clock (docs/DESIGN.md §7): frames on a fixed-rate monotonic schedule.

Deadlines are ``t0 + k / fps`` on ``time.perf_counter``, never "sleep a
period" (which drifts). A frame that wakes late is still drawn once; when the
clock falls more than a frame behind it skips ahead rather than bursting, and
counts what it skipped. The clock and the sleep are injected so tests can run
on simulated time.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

WAKE_SWITCH_S = 0.0001   # a waking frame thread takes the interpreter within this of asking
WORK_SWITCH_S = 0.002    # ... and, computing a frame (about 1 ms for four avatars), keeps it


def favour_the_frame_thread() -> float:
    """Let the frame thread wake on time beside a thread computing in Python
    (the worker planning, the window drawing).

    Waking from a sleep, a thread waits one switch interval before it makes
    the holder drop the interpreter, and every call that lets it go and
    takes it again (numpy's loops, the kernels) restarts that wait: with the
    default 5 ms the frame thread's p99 lateness is 0.5-2.1 ms at one
    avatar and up to 8.5 ms at four, with 0.1 ms 0.3-0.5 and 0.25-2.1 ms
    (bench live, docs/DESIGN.md §7). Returns the switch interval it replaced."""
    replaced = sys.getswitchinterval()
    sys.setswitchinterval(WAKE_SWITCH_S)
    return replaced


def realtime_priority(priority: int) -> int:
    """Ask for realtime (SCHED_FIFO) scheduling of the calling thread at
    ``priority``; the priority it has after (0: ordinary scheduling, also
    when the system refuses, as it does without root or an rtprio limit).

    On a machine also running the worker, JACK, a receiver and a sequencer,
    an ordinary thread waits its turn for a core when it wakes; a realtime
    one takes it. The frame thread sleeps most of every period and gives the
    interpreter up at each sleep, so it cannot keep a core from the rest."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return 0
    try:
        os.sched_setscheduler(threading.get_native_id(), os.SCHED_FIFO, os.sched_param(priority))
    except OSError:
        return 0
    return priority


def release_the_interpreter(switch_interval_s: float) -> None:
    """Undo ``favour_the_frame_thread``, given the interval it replaced (a
    process that goes on after its show)."""
    sys.setswitchinterval(switch_interval_s)


@contextmanager
def frame_work() -> Iterator[None]:
    """The frame thread computing a frame: the short interval that wakes it
    would also let a worker take turns with it every 0.1 ms, doubling a
    frame's time, so while it computes the interval is longer."""
    sys.setswitchinterval(WORK_SWITCH_S)
    try:
        yield
    finally:
        sys.setswitchinterval(WAKE_SWITCH_S)


@dataclass(slots=True)
class ClockStats:
    frames: int = 0
    late: int = 0            # woke more than half a period after the deadline
    skipped: int = 0         # deadlines dropped to catch up
    worst_error_s: float = 0.0
    errors: deque = field(default_factory=lambda: deque(maxlen=4096))  # recent wake - deadline

    def record(self, error: float, period: float) -> None:
        """One frame that went out ``error`` seconds after its deadline."""
        self.frames += 1
        self.errors.append(error)
        if error > self.worst_error_s:
            self.worst_error_s = error
        if error > period / 2:
            self.late += 1

    def recent(self) -> dict[str, float]:
        a = np.asarray(self.errors, dtype=float)
        if a.size == 0:
            return {"median_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        return {"median_ms": float(np.median(a) * 1e3),
                "p99_ms": float(np.percentile(a, 99) * 1e3),
                "max_ms": float(a.max() * 1e3)}


@dataclass(slots=True)
class FrameClock:
    fps: float
    now: Callable[[], float] = time.perf_counter
    sleep: Callable[[float], None] = time.sleep
    stats: ClockStats = field(default_factory=ClockStats)
    _t0: float | None = None
    _k: int = 0

    @property
    def period(self) -> float:
        return 1.0 / self.fps

    def start(self, t0: float | None = None) -> float:
        self._t0 = self.now() if t0 is None else t0
        self._k = 0
        return self._t0

    def deadline(self, k: int | None = None) -> float:
        assert self._t0 is not None, "start() the clock first"
        return self._t0 + (self._k if k is None else k) * self.period

    def sleep_until(self, t: float) -> float:
        """Sleep until ``t`` on the clock (at once if it has passed); how late it woke."""
        remaining = t - self.now()
        if remaining > 0:
            self.sleep(remaining)
        return self.now() - t

    def wait(self, stop: Callable[[], bool] = lambda: False, max_sleep: float = 0.05,
             record: bool = True) -> float | None:
        """Sleep until the next deadline and return it; None if ``stop()`` turned true.
        Sleeps in slices of at most ``max_sleep`` so a stop request is seen promptly.
        ``record``: count the wake's lateness in the stats (False: the caller
        records when its frame went out, ``stats.record``)."""
        target = self.deadline()
        while True:
            if stop():
                return None
            remaining = target - self.now()
            if remaining <= 0:
                break
            self.sleep(min(remaining, max_sleep))
        error = self.now() - target
        stats = self.stats
        if record:
            stats.record(error, self.period)
        behind = int(error // self.period)
        if behind > 0:  # more than a whole frame late: skip, don't burst
            stats.skipped += behind
            self._k += behind
        self._k += 1
        return target
