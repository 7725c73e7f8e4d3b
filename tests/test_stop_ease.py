"""The stop eases: on SIGTERM or Ctrl-C the avatar reaches its
ready pose over at least 0.3 s, no wrist moving further in a frame than the
wrist speed limit (``motion.wrist_speed_max``) allows, and the daemon still
exits within 1 s. Judged on the VMC frames a real daemon sends (FK of the
received rotations), as a receiver sees them. (Input loss: the performers
hear All Notes Off and plan their own way to rest; tests/test_faults.py
``test_jack_server_killed_and_restarted`` measures that.)"""
from __future__ import annotations

import signal
import time

import numpy as np
import pytest

from live.body.rig import DEFAULT_RIG, forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.motion.params import MotionParams
from live.runtime.stop_ease import EASE_S, LATEST_S, Leaving, ease_weight
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.faultkit import KernelStampedRecorder
from tests.support.oscwire import hanim_pose, vmc_frames

FPS = 60.0


def test_the_ease_reaches_the_ready_pose_within_the_speed_limit():
    """Pure: a hand 17 cm out (the issue's jump) moving on, eased over EASE_S."""
    period = 1.0 / FPS
    ready = ((0.2, 0.9, 0.1), (-0.2, 0.9, 0.1), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
             (0.0, -1.0, 0.0), (0.0, -1.0, 0.0))
    step_m = 3.0 * period
    way, t, shown, steps = Leaving(0.0, 10.0), 0.0, [], []
    while not way.done(t, ready):
        r = way.render_s
        plan = ((0.2 + 0.17 * np.cos(r), 1.1, 0.3),) + ready[1:]     # the plan goes on moving
        rows, way = way.step(t, period, plan, ready, step_m)
        if shown:
            steps.append(np.linalg.norm(np.subtract(rows[0], shown[-1][0])))
        shown.append(rows)
        t += period
    assert shown[-1] == ready
    assert EASE_S >= 0.3 and EASE_S <= t <= LATEST_S
    assert max(steps) <= step_m + 1e-12
    assert ease_weight(0.0) == 0.0 and ease_weight(EASE_S) == 1.0


@pytest.mark.realtime
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_stopped_daemon_eases_to_the_ready_pose(tmp_path, sig):
    rig = load_rig(DEFAULT_RIG)
    wrists = [rig.index("r_wrist"), rig.index("l_wrist")]
    limit = MotionParams.from_config(load_config()).wrist_speed_max / FPS
    with KernelStampedRecorder() as vmc:
        daemon = DaemonProcess("demo", "--lookahead", "0.5", "--fps", str(FPS), "--no-control",
                               "--vmc", f"127.0.0.1:{vmc.port}", tmp_path=tmp_path).start()
        try:
            deadline = time.monotonic() + 20.0
            while len(vmc_frames(vmc.datagrams)) < 3.0 * FPS and time.monotonic() < deadline:
                time.sleep(0.05)        # the demo plays 2.5 s and more: the arms are out
            time.sleep(0.5)
            t_signal = time.perf_counter()
            exit_s = daemon.stop(sig)
        finally:
            if daemon.proc.poll() is None:
                daemon.proc.kill()
        time.sleep(0.1)
    assert daemon.proc.returncode == 0, daemon.stderr()
    frames = [(t, forward_kinematics(rig, hanim_pose(rig, m)).positions[wrists])
              for t, m in vmc_frames(vmc.datagrams)]
    ready = frames[-1][1]
    before = [p for t, p in frames if t < t_signal]
    after = [(t, p) for t, p in frames if t >= t_signal]
    out_at_stop = float(np.linalg.norm(before[-1] - ready, axis=1).max())
    # per frame of the stream (a frame lost doubles a step, not the speed)
    steps = [float(np.linalg.norm(b - a, axis=1).max()) / max(1, round((tb - ta) * FPS))
             for (ta, a), (tb, b) in zip(frames[len(before) - 1:], frames[len(before):], strict=False)]
    moving = [t for (t, p), (_, q) in zip(after, after[1:], strict=False)
              if np.linalg.norm(q - p, axis=1).max() > 1e-4]
    eased_s = (moving[-1] - t_signal) if moving else 0.0
    print(f"\n{signal.Signals(sig).name}: a wrist {out_at_stop * 100:.1f} cm from the ready pose "
          f"at the signal; eased over {eased_s:.2f} s in {len(after)} frames, largest step "
          f"{max(steps) * 100:.2f} cm/frame (limit {limit * 100:.1f}); exit {exit_s:.2f} s")
    assert out_at_stop > 0.05, "the arms were at rest already: nothing to ease"
    assert max(steps) <= limit
    assert eased_s >= 0.3
    assert stopped_in_time(daemon, exit_s)
