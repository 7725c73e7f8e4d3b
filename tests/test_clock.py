"""The frame clock on simulated time: no drift, late frames counted, prompt stop;
and the daemon's frames after a stall."""
from __future__ import annotations

import time

import pytest

from live.runtime.frame_clock import FrameClock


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


def test_a_frame_whose_send_a_stall_outlived_is_dropped_not_sent_stale():
    """The daemon computes each pose a period before its deadline. A stall
    between the two (the machine, a JACK server starting) would send that
    pose late, followed at once by one a stall's motion ahead: a jump the
    viewer sees. Such a frame is dropped instead; every frame that goes out
    leaves within a period of its deadline, and the frames resume on the grid."""
    import socket

    from live.runtime.band import PerformerSetup
    from live.runtime.daemon import Daemon, RunOptions
    from tests.support.jack import wait_until

    stall_s, calls = 0.15, []

    def sleep(seconds: float) -> None:
        calls.append(seconds)
        time.sleep(seconds + (stall_s if len(calls) == 90 else 0.0))

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vmc_rx:
        vmc_rx.bind(("127.0.0.1", 0))
        options = RunOptions(source="demo", lookahead_s=0.3, speed=4.0, control=None,
                             setup=PerformerSetup(vmc=vmc_rx.getsockname()))
        daemon = Daemon(options, status=lambda line: None)
        daemon.clock = FrameClock(options.fps, now=daemon.now, sleep=sleep)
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
