"""Several performers in one daemon (docs/DESIGN.md §7): each its own channels, rig,
preset and VMC port, all fed by one source and one frame clock."""
from __future__ import annotations

import signal

import numpy as np
import pytest
import yaml

from live.body.rigs import load_rig
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.jack import wait_until
from tests.support.oscwire import UdpRecorder, vmc_frames

pytestmark = pytest.mark.realtime


def upper_arm_rotations(datagrams, rig):
    """The RightUpperArm quaternion of every frame received."""
    bone = rig.unity_bones[rig.index("r_shoulder")]
    out = []
    for _, messages in vmc_frames(datagrams):
        for address, _, args in messages:
            if address == "/VMC/Ext/Bone/Pos" and args[0] == bone:
                out.append(args[4:8])
    return np.array(out)


def test_a_band_of_two_avatars_gets_two_streams(tmp_path):
    with UdpRecorder() as flute, UdpRecorder() as guitar:
        config = {"performers": [
            {"name": "flute", "melody_channel": 1, "rhythm_channel": 2, "rig": "adult",
             "preset": "classical", "vmc": f"127.0.0.1:{flute.port}"},
            {"name": "guitar", "melody_channel": 2, "rhythm_channel": "clock", "rig": "child",
             "preset": "country", "vmc": f"127.0.0.1:{guitar.port}"},
        ]}
        path = tmp_path / "band.yaml"
        path.write_text(yaml.safe_dump(config))
        daemon = DaemonProcess("demo", "--config", str(path), "--lookahead", "1.0",
                               "--no-control", tmp_path=tmp_path).start()
        try:
            # until both streams carried 7 s of frames (start-up takes seconds on a loaded machine)
            wait_until(lambda: min(len(vmc_frames(flute.datagrams)),
                                   len(vmc_frames(guitar.datagrams))) >= 7 * 60,
                       timeout=40.0, step=0.5)
        finally:
            exit_s = daemon.stop(signal.SIGINT)
        assert stopped_in_time(daemon, exit_s) and daemon.proc.returncode == 0, daemon.stderr()
        stats = daemon.stats()
    names = [p["name"] for p in stats["performers"]]
    assert names == ["flute", "guitar"]
    flute_p, guitar_p = stats["performers"]
    assert (flute_p["melody_channel"], flute_p["rig"]) == (1, "adult")
    assert (guitar_p["melody_channel"], guitar_p["rhythm_channel"], guitar_p["rig"]) == (2, "clock", "child")
    assert flute_p["notes"] > 0 and guitar_p["notes"] > flute_p["notes"]   # the guitar plays more
    a = upper_arm_rotations(flute.datagrams, load_rig("adult"))
    b = upper_arm_rotations(guitar.datagrams, load_rig("child"))
    assert len(a) > 400 and len(b) > 400          # both streams at the frame rate
    n = min(len(a), len(b))
    assert np.abs(a[:n] - b[:n]).max() > 0.05     # two different performances


def test_a_bad_performer_entry_is_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"performers": [{"name": "x", "melody_channel": 40}]}))
    daemon = DaemonProcess("demo", "--config", str(path), "--no-control", tmp_path=tmp_path).start()
    code = daemon.wait(30)
    err = daemon.stderr().strip().splitlines()
    assert code == 2
    assert err == ["live-motion: error: performers[0].melody_channel = 40: must be 1-16 or auto"], err
