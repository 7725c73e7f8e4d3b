"""/VMC/Ext/T counts from the start of the stream and is never negative: in the
encoder whatever time it is given, and in the daemon's stream from its first
frame on, look-ahead or not."""
from __future__ import annotations

import math
import signal
import time

import numpy as np
import pytest

from live.body.rig import rest_pose
from live.body.rigs import load_rig
from live.output.vmc import VmcEncoder
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.oscwire import UdpRecorder, decode, vmc_frames

pytestmark = pytest.mark.realtime

LOOKAHEAD_S = 2.0   # the avatar runs this far behind: the first 2 s of frames render t < 0


def time_of(datagrams: list[bytes]) -> float | None:
    values = [args[0] for d in datagrams for address, _, args in decode(d)
              if address == "/VMC/Ext/T"]
    assert len(values) <= 1
    return values[0] if values else None


@pytest.mark.parametrize(("t", "sent"), [
    (-3.996, 0.0), (-1e-9, 0.0), (0.0, 0.0), (0.5, 0.5), (123.25, 123.25),
    (math.nan, 0.0), (-math.inf, 0.0),
])
def test_encoder_never_sends_a_negative_time(t: float, sent: float) -> None:
    rig = load_rig("adult")
    assert time_of(VmcEncoder(rig).encode(rest_pose(rig), t)) == pytest.approx(sent)


def test_daemon_stream_time_starts_at_zero_and_follows_the_clock(tmp_path) -> None:
    config = tmp_path / "often.yaml"
    config.write_text("vmc:\n  status_interval_s: 0.1\n")   # T ten times a second
    with UdpRecorder() as vmc:
        daemon = DaemonProcess("demo", "--lookahead", str(LOOKAHEAD_S), "--vmc",
                               f"127.0.0.1:{vmc.port}", "--no-control", "--config", str(config),
                               tmp_path=tmp_path).start()
        try:   # the daemon takes a few seconds to start: wait for 1 s past the look-ahead
            give_up = time.monotonic() + 60.0
            while time.monotonic() < give_up and (
                    not vmc.datagrams
                    or vmc.datagrams[-1][0] - vmc.datagrams[0][0] < LOOKAHEAD_S + 1.0):
                assert daemon.proc.poll() is None, daemon.stderr()
                time.sleep(0.1)
        finally:
            exit_s = daemon.stop(signal.SIGINT)
        assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s), daemon.stderr()
    stamped = [(arrival, args[0]) for arrival, messages in vmc_frames(vmc.datagrams)
               for address, _, args in messages if address == "/VMC/Ext/T"]
    arrival, t = np.array(stamped).T
    assert len(t) > 5 * (LOOKAHEAD_S + 1.0)     # about 8 a second: every 0.1 s, on a frame
    assert t.min() >= 0.0
    assert t[0] < 0.25                         # the stream's first frame is its start
    assert (np.diff(t) > 0).all()              # it counts up, through the look-ahead too
    # T runs with the wall clock: arrival minus T is constant up to the frame
    # scheduling and transport jitter of a shared machine.
    drift = arrival - t
    assert drift.max() - drift.min() < 0.25, drift
    assert t[-1] == pytest.approx(arrival[-1] - arrival[0] + t[0], abs=0.25)
