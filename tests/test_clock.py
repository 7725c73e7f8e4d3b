"""The frame clock on simulated time: no drift, late frames counted, prompt stop;
and the daemon's frames after a stall."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from live.runtime.frame_clock import FrameClock

pytestmark = pytest.mark.realtime


class FakeTime:
    def __init__(self, jitter=0.0):
        self.t = 100.0
        self.jitter = jitter
        self.sleeps = []

    def now(self):
        return self.t

    def sleep(self, dt):
        self.sleeps.append(dt)
        self.t += dt + self.jitter


def test_deadlines_do_not_drift_despite_oversleeping():
    fake = FakeTime(jitter=0.0004)          # every sleep overshoots by 0.4 ms
    clock = FrameClock(60.0, now=fake.now, sleep=fake.sleep)
    t0 = clock.start()
    deadlines = [clock.wait() for _ in range(600)]
    assert deadlines[-1] == pytest.approx(t0 + 599 / 60.0)
    assert fake.t - deadlines[-1] < 0.001   # the error does not accumulate
    assert clock.stats.late == 0 and clock.stats.skipped == 0
    assert clock.stats.recent()["p99_ms"] == pytest.approx(0.4, abs=0.01)


def test_a_stall_is_counted_and_skipped_not_burst():
    fake = FakeTime()
    clock = FrameClock(100.0, now=fake.now, sleep=fake.sleep)
    clock.start()
    clock.wait()
    fake.t += 0.055                          # the process stalls for 55 ms
    clock.wait()
    assert clock.stats.late == 1
    assert clock.stats.skipped == 4
    nxt = clock.wait()
    assert nxt > fake.t - 0.01 and nxt <= fake.t


def test_stop_is_seen_within_a_sleep_slice():
    fake = FakeTime()
    clock = FrameClock(1.0, now=fake.now, sleep=fake.sleep)
    clock.start()
    clock.wait()
    calls = []

    def stop():
        calls.append(fake.t)
        return len(calls) > 2

    assert clock.wait(stop=stop, max_sleep=0.05) is None
    assert max(fake.sleeps[-2:]) <= 0.05


def _demo_daemon(vmc_rx, sleep):
    """A daemon playing the demo at 4x into ``vmc_rx`` (bound here), its frame
    clock sleeping through ``sleep``; not started."""
    from live.runtime.band import PerformerSetup
    from live.runtime.daemon import Daemon, RunOptions

    vmc_rx.bind(("127.0.0.1", 0))
    options = RunOptions(source="demo", lookahead_s=0.3, speed=4.0, control=None,
                         setup=PerformerSetup(vmc=vmc_rx.getsockname()))
    daemon = Daemon(options, status=lambda line: None)
    daemon.clock = FrameClock(options.fps, now=daemon.now, sleep=sleep)
    return daemon


def test_a_frame_whose_send_a_stall_outlived_is_dropped_not_sent_stale():
    """The daemon computes each pose a period before its deadline. A stall
    between the two (the machine, a JACK server starting) would send that
    pose late, followed at once by one a stall's motion ahead: a jump the
    viewer sees. Such a frame is dropped instead; every frame that goes out
    leaves within a period of its deadline, and the frames resume on the grid."""
    import socket

    from tests.support.jack import wait_until

    stall_s, calls = 0.15, []

    def sleep(seconds: float) -> None:
        calls.append(seconds)
        time.sleep(seconds + (stall_s if len(calls) == 90 else 0.0))

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vmc_rx:
        daemon = _demo_daemon(vmc_rx, sleep)
        options = daemon.options
        daemon.start()
        try:
            assert wait_until(lambda: len(calls) > 150, timeout=10.0)
            vmc = daemon.stations[0].sinks[0].stats()
            clock = daemon.clock.stats
        finally:
            daemon.close()
    period_ms = 1e3 / options.fps
    assert clock.worst_error_s > stall_s              # the stall happened, on a frame's wait
    assert clock.skipped >= 1
    assert vmc.sent > 100 and vmc.late_max_ms < period_ms, vmc


def test_the_frame_thread_waits_with_a_short_switch_interval_and_computes_with_a_longer_one():
    """The interpreter's policy for a show (frame_clock.favour_the_frame_thread):
    every sleep of the frame thread is taken at the short interval that wakes
    it on time, every frame computed at the longer one, the collector is left
    as it was (freezing the start-up heap out of it measured no gain once the
    hot stages were compiled: docs/DESIGN.md §7), and closing gives the
    interval back."""
    import gc
    import socket
    import sys

    from live.runtime.frame_clock import WAKE_SWITCH_S, WORK_SWITCH_S
    from tests.support.jack import wait_until

    asleep, computing, frozen = [], [], []

    def sleep(seconds: float) -> None:
        asleep.append(sys.getswitchinterval())
        frozen.append(gc.get_freeze_count())
        time.sleep(seconds)

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vmc_rx:
        daemon = _demo_daemon(vmc_rx, sleep)
        options = daemon.options
        frame = daemon._frame

        def timed_frame(*args):
            computing.append(sys.getswitchinterval())
            return frame(*args)

        daemon._frame = timed_frame
        saved, before = sys.getswitchinterval(), 0.003     # a caller's own interval, given back
        sys.setswitchinterval(before)
        daemon.start()
        try:
            assert wait_until(lambda: len(computing) > 60, timeout=10.0)
            priority = daemon.snapshot().clock.priority
        finally:
            daemon.close()
            after = sys.getswitchinterval()
            sys.setswitchinterval(saved)
    assert priority == options.frame_priority > 0      # granted: the suite runs as root
    assert asleep and all(s == pytest.approx(WAKE_SWITCH_S) for s in asleep)
    assert all(s == pytest.approx(WORK_SWITCH_S) for s in computing)
    assert max(frozen) == 0 and gc.get_freeze_count() == 0
    assert after == pytest.approx(before)


def test_the_frame_thread_is_scheduled_realtime_where_the_system_grants_it():
    """``realtime_priority`` puts the calling thread, and only it, under
    SCHED_FIFO; refused (an ordinary user with no rtprio limit) it answers 0
    and the thread goes on as it was."""
    import os
    import subprocess
    import sys
    import threading

    from live.runtime.frame_clock import realtime_priority

    got = {}

    def frame_thread() -> None:
        got["priority"] = realtime_priority(7)
        me = threading.get_native_id()
        got["policy"], got["param"] = os.sched_getscheduler(me), os.sched_getparam(me).sched_priority

    thread = threading.Thread(target=frame_thread)
    thread.start()
    thread.join(5.0)
    assert got == {"priority": 7, "policy": os.SCHED_FIFO, "param": 7}   # as root
    assert os.sched_getscheduler(0) == os.SCHED_OTHER          # the test's own thread is untouched
    assert realtime_priority(0) == 0

    def no_rtprio_limit() -> None:
        import resource
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))

    # an ordinary user's rights: no CAP_SYS_NICE (setpriv, util-linux) and no rtprio limit
    code = ("import os; from live.runtime.frame_clock import realtime_priority; "
            "print(realtime_priority(5), os.sched_getscheduler(0) == os.SCHED_OTHER)")
    out = subprocess.run(["setpriv", "--bounding-set=-sys_nice", sys.executable, "-c", code],
                         capture_output=True, text=True, timeout=60, preexec_fn=no_rtprio_limit,
                         cwd=Path(__file__).resolve().parents[1])
    assert out.stdout.split() == ["0", "True"], out.stderr
