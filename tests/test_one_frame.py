"""The live frame's path (``MotionPlan.sample``/``sample_rows``, the IK, the
fingers and legs laid on (live/motion/layers.py) and FK called for one frame)
gives the offline render's numbers: one frame at a time, as the daemon asks
for it (``Performer.pose_at``), equals the offline render, on real music and
every rig."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.ik import elbow_turns, solve_pose, solve_pose_rows
from live.body.rig import Pose, forward_kinematics
from live.motion.layers import with_limbs
from live.render.offline import render_plan
from tests.support.motion_support import RIGS, planned

FRAMES = 240


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("piece", ["demo", "reel"])
def test_the_live_frame_equals_the_offline_render(piece: str, rig: str) -> None:
    P = planned(piece, rig)
    times = np.linspace(-0.5, P.song.duration_s + 1.0, FRAMES)
    offline = render_plan(P.plan, P.rig, times)
    many = P.plan.sample_many(times)
    bent = 0
    for k, t in enumerate(times):
        targets = P.plan.sample(float(t))
        for name in ("right_wrist", "left_wrist", "torso", "head", "hands"):
            assert np.abs(getattr(targets, name) - getattr(many, name)[k]).max() < 1e-12, (k, name)
        pose = solve_pose(P.rig, targets)
        # the frame thread's path, the plan's floats straight into the IK: the same pose
        rows = P.plan.sample_rows(float(t))
        floats = solve_pose_rows(P.rig, rows)
        assert np.array_equal(floats.rotations, pose.rotations), k
        assert np.array_equal(floats.root_position, pose.root_position)
        # then the fingers and legs, as the frame thread lays them on (Performer.limbs_at)
        live = with_limbs(P.rig, P.plan, float(t), floats, rows[3][0])
        fk = forward_kinematics(P.rig, live)
        assert np.abs(live.rotations - offline.pose.rotations[k]).max() < 1e-9, k
        assert np.abs(live.root_position - offline.pose.root_position[k]).max() < 1e-12
        assert np.abs(fk.positions - offline.positions[k]).max() < 1e-9, k
        wrists = pose.rotations[[P.rig.index("r_wrist"), P.rig.index("l_wrist")], 3]
        bent += int(np.any(wrists < np.cos(np.radians(1.0))))
    # the paths that could differ are exercised: swung elbows and bent wrists
    turned = np.count_nonzero(np.abs(elbow_turns(P.rig, many)) > 0.02)
    assert turned > 5 and bent > FRAMES // 4, (turned, bent)


@pytest.mark.parametrize("rig", RIGS)
def test_fk_of_one_pose_and_of_many_equal_a_joint_by_joint_reference(rig: str) -> None:
    """Solved poses (identity legs and pelvis) and random ones with some
    identity joints: FK of each pose alone and of all of them at once equal
    scipy's rotations composed joint by joint."""
    P = planned("reel", rig)
    solved = P.pose(np.linspace(0.0, P.song.duration_s, 60))
    rng = np.random.default_rng(3)
    n = len(P.rig)
    local = Rotation.random(60 * n, random_state=4).as_quat().reshape(60, n, 4)
    local[rng.random((60, n)) < 0.4] = (0.0, 0.0, 0.0, 1.0)
    wild = Pose(rng.normal(size=(60, 3)), local)
    for poses in (solved, wild):
        many = forward_kinematics(P.rig, poses)
        for k in range(len(poses)):
            one = forward_kinematics(P.rig, poses.frame(k))
            assert np.array_equal(one.positions, many.positions[k])
            assert np.array_equal(one.rotations, many.rotations[k])
            world = [Rotation.from_quat(poses.rotations[k, 0])]
            pos = [poses.root_position[k]]
            for j in range(1, len(P.rig)):
                p = P.rig.parents[j]
                world.append(world[p] * Rotation.from_quat(poses.rotations[k, j]))
                pos.append(pos[p] + world[p].apply(P.rig.offsets[j]))
            assert np.abs(np.array(pos) - one.positions).max() < 1e-12
            want = np.array([r.as_quat() for r in world])
            assert np.allclose(np.abs(np.sum(want * one.rotations, axis=-1)), 1.0, atol=1e-12)


def test_timeline_sampling_equals_sample_one_in_any_order() -> None:
    """Timeline.sample finds each time's part by one sort: times in any order,
    before the first part and after the last, give sample_one's positions."""
    P = planned("demo")
    rng = np.random.default_rng(8)
    times = rng.permutation(np.concatenate([np.linspace(-3.0, P.song.duration_s + 3.0, 700),
                                            [p.start for p in P.plan.right.parts[1:]]]))
    for line in (P.plan.right, P.plan.left):
        assert len(line.parts) > 5
        got = line.sample(times)
        want = np.array([line.sample_one(float(t)) for t in times])
        assert np.abs(got - want).max() < 1e-12
        grid = line.sample(times[:400].reshape(50, 8))           # leading dims kept
        assert grid.shape == (50, 8, 3) and np.abs(grid.reshape(-1, 3) - want[:400]).max() < 1e-12
