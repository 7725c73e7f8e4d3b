"""The frame clock on simulated time: no drift, late frames counted, prompt stop."""
from __future__ import annotations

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
