"""The body's kernels (live/body/ik.py, rig.py's FK, rotations.py) run as the
plain Python they are written in under ``NUMBA_DISABLE_JIT=1`` and give the
compiled numbers: the logic is tested where numba cannot compile, and the
compiled code is what that Python says."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from live.body.ik import elbow_turns, solve_pose
from live.body.rig import forward_kinematics
from tests.support.motion_support import RIGS, planned

_PLAIN = textwrap.dedent("""
    import sys
    import numpy as np
    import numba
    from live.body.ik import BodyTargets, elbow_turns, solve_pose
    from live.body.rig import forward_kinematics
    from live.body.rigs import load_rig
    from live.body.rotations import mul
    assert not isinstance(mul, numba.core.registry.CPUDispatcher), "the kernels compiled"
    data = dict(np.load(sys.argv[1]))
    rig = load_rig(sys.argv[2])
    targets = BodyTargets(data["right"], data["left"], data["torso"], data["head"], data["hands"])
    pose = solve_pose(rig, targets)
    fk = forward_kinematics(rig, pose)
    np.savez(sys.argv[3], rotations=pose.rotations, positions=fk.positions,
             world=fk.rotations, turns=elbow_turns(rig, targets))
""")


@pytest.mark.parametrize("rig", RIGS)
def test_the_body_kernels_as_plain_python_give_the_compiled_numbers(rig: str,
                                                                    tmp_path: Path) -> None:
    P = planned("reel", rig)
    t = P.plan.sample_many(np.linspace(0.0, P.song.duration_s, 300))
    np.savez(tmp_path / "in.npz", right=t.right_wrist, left=t.left_wrist, torso=t.torso,
             head=t.head, hands=t.hands)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    subprocess.run([sys.executable, "-c", _PLAIN, str(tmp_path / "in.npz"), P.rig.source or rig,
                    str(tmp_path / "out.npz")], check=True, env=env, timeout=300)
    plain = np.load(tmp_path / "out.npz")
    pose = solve_pose(P.rig, t)
    fk = forward_kinematics(P.rig, pose)
    turns = elbow_turns(P.rig, t)
    assert np.count_nonzero(np.abs(turns) > 0.02) > 5        # the swivel's path ran
    assert np.abs(plain["rotations"] - pose.rotations).max() < 1e-12
    assert np.abs(plain["positions"] - fk.positions).max() < 1e-12
    assert np.abs(plain["world"] - fk.rotations).max() < 1e-12
    assert np.abs(plain["turns"] - turns).max() < 1e-12
