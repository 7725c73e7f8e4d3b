"""live.body.spine: the rig's Spine bend shared by an avatar's Chest (and
UpperChest) in the VMC stream and the drawn avatar. The shares compose to
the rig's rotation, the head and arms turn exactly as the rig turns them,
and for the demo's motion they end within a couple of millimetres of where
the rig puts them."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.body.spine import carried_joints, share, share_one, spine_points, spread
from live.output.vmc import VmcLayout
from tests.support.avatar_files import AVATAR, sent_bones

# Unity's left-handed axes <-> H-Anim's: the same sign flip both ways
TO_HANIM_Q = np.array([1.0, -1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def rig():
    return load_rig(AVATAR)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_shares_compose_to_the_rotation(n: int) -> None:
    q = Rotation.random(50, random_state=n).as_quat()
    s = share(q, n)
    composed = Rotation.identity(50)
    for _ in range(n):
        composed = composed * Rotation.from_quat(s)
    assert np.allclose((composed * Rotation.from_quat(q).inv()).magnitude(), 0.0, atol=1e-9)
    # the same axis, an n-th of the angle
    assert np.allclose(Rotation.from_quat(s).magnitude() * n, Rotation.from_quat(q).magnitude())
    for a, b in zip(q[:10], s[:10], strict=True):
        one = np.asarray(share_one(a, n))
        assert np.allclose(one, b, atol=1e-12) or np.allclose(one, -b, atol=1e-12)


def test_the_avatars_chest_shares_the_bend(rig) -> None:
    assert rig.vmc_spine_shares == ("Chest",)           # no UpperChest in this file
    points = spine_points(rig)
    assert len(points) == 2 and points[1][1] > points[0][1] + 0.05
    layout = VmcLayout.for_rig(rig)
    assert [layout.bone_names[r] for r in layout.shared_rows] == ["Spine", "Chest"]
    assert VmcLayout.for_rig(load_rig("adult")).shared_rows == ()


def stream_rotations(rig, pose) -> dict[str, Rotation]:
    """The stream's local rotations by bone, back in H-Anim axes."""
    return {b: Rotation.from_quat(np.asarray(args[3:]) * TO_HANIM_Q)
            for b, args in sent_bones(rig, pose).items() if b != "root"}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_spine_times_chest_is_the_rigs_spine_and_the_head_turns_as_the_rig(rig, seed) -> None:
    rot = Rotation.random(len(rig), random_state=seed).as_quat()
    pose = Pose(rig.offsets[0], rot)
    sent = stream_rotations(rig, pose)
    vl5 = Rotation.from_quat(rot[rig.index("vl5")])
    assert (sent["Spine"] * sent["Chest"] * vl5.inv()).magnitude() < 1e-6
    assert sent["Spine"].magnitude() == pytest.approx(vl5.magnitude() / 2, abs=1e-6)
    # the receiver's chain to the head (Neck at rest) gives the rig's world rotation
    fk = forward_kinematics(rig, pose)
    head = sent["Hips"] * sent["Spine"] * sent["Chest"] * sent["Neck"] * sent["Head"]
    want = Rotation.from_quat(fk.rotations[rig.index("skullbase")])
    assert (head * want.inv()).magnitude() < 1e-5
    hand = (sent["Hips"] * sent["Spine"] * sent["Chest"] * sent["RightShoulder"]
            * sent["RightUpperArm"] * sent["RightLowerArm"] * sent["RightHand"])
    assert (hand * Rotation.from_quat(fk.rotations[rig.index("r_wrist")]).inv()).magnitude() < 1e-5


def test_the_shift_is_zero_at_rest_and_the_top_bone_lands_on_the_chain(rig) -> None:
    rots, pos, shift = spread(rig, rest_pose(rig))
    assert np.allclose(shift, 0.0) and np.allclose(pos, spine_points(rig))
    pose = Pose(rig.offsets[0], rest_pose(rig).rotations.copy())
    pose.rotations[rig.index("vl5")] = Rotation.from_euler("z", 30, degrees=True).as_quat()
    rots, pos, shift = spread(rig, pose)
    # a 30 degree bend, half of it at the chest 8 cm up: the top moves by about
    # 8 cm * 2 sin(7.5 deg) = 2 cm, sideways
    assert 0.015 < np.linalg.norm(shift) < 0.025
    top = Rotation.from_quat(forward_kinematics(rig, pose).rotations[rig.index("vl5")])
    assert (Rotation.from_quat(rots[-1]) * top.inv()).magnitude() < 1e-9


def test_for_the_demos_motion_the_head_and_hands_end_where_they_did(rig) -> None:
    """The price of the spread, measured on the planner's own motion."""
    from live.config.loader import load_config
    from live.midi.song import load_song
    from live.motion.params import MotionParams
    from live.motion.planner import plan_song
    from live.render.offline import render_plan
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams
    config = load_config()
    song = load_song("demo", config=config)
    segments = segment_notes(song.notes, SegmentParams.from_config(config).for_notes(song.notes))
    plan = plan_song(segments, rig, MotionParams.from_config(config))
    poses = render_plan(plan, rig, np.arange(0.0, song.duration_s, 0.1)).pose
    _, _, shift = spread(rig, poses)
    moved = np.linalg.norm(shift, axis=-1)
    assert moved.max() < 0.003                                # under 3 mm, every frame
    assert {rig.index(j) for j in ("skullbase", "r_wrist", "l_wrist")} <= set(carried_joints(rig))
