"""live.render.bvh, read back with the independent PyPI ``bvh`` parser."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh

from live.body.ik import BodyTargets, reach_limits, solve_pose
from live.body.rig import Pose, joint_positions, rest_pose
from live.body.rigs import load_rig
from live.render.bvh import bvh_text, depth_first, write_bvh
from tests.support.corpus import axis_rotation

MM = 1e-3


def _clip(rig, frames: int, seed: int = 0) -> Pose:
    """A solved clip: random reachable wrists, torso and head turns, a moving root."""
    rng = np.random.default_rng(seed)

    def wrists(side: str) -> np.ndarray:
        lo, hi = reach_limits(rig, side)
        n = rng.normal(size=(frames, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return rig.shoulder(side) + n * rng.uniform(lo, hi, (frames, 1))
    targets = BodyTargets(wrists("right"), wrists("left"), rng.normal(size=(frames, 3)) * 0.3,
                          rng.normal(size=(frames, 3)) * 0.3)
    root = rig.offsets[0] + rng.normal(size=(frames, 3)) * 0.1
    return solve_pose(rig, targets, root)


def _decode_positions(parsed: Bvh) -> tuple[list[str], np.ndarray]:
    """Joint world positions per frame from the parsed file alone: BVH channel
    semantics (R = product of the rotation channels in their listed order)."""
    names = parsed.get_joints_names()
    frames = np.array(parsed.frames, dtype=float)
    count = len(frames)
    world_rot: dict[str, np.ndarray] = {}
    world_pos: dict[str, np.ndarray] = {}
    for name in names:
        channels = parsed.joint_channels(name)
        start = parsed.get_joint_channels_index(name)
        values = {ch: frames[:, start + k] for k, ch in enumerate(channels)}
        local = np.broadcast_to(np.eye(3), (count, 3, 3))
        for ch in channels:
            if ch.endswith("rotation"):
                local = local @ axis_rotation(ch[0], values[ch])
        parent = parsed.joint_parent(name)
        offset = np.array(parsed.joint_offset(name))
        if parent is None:
            world_pos[name] = np.stack([values[f"{a}position"] for a in "XYZ"], axis=-1)
            world_rot[name] = local
        else:
            p = parent.name
            world_pos[name] = world_pos[p] + (world_rot[p] @ offset)
            world_rot[name] = world_rot[p] @ local
    return names, np.stack([world_pos[n] for n in names], axis=1)


@pytest.mark.parametrize("name", ["adult", "child", "tall"])
def test_bvh_reads_back_with_the_bvh_package(name: str, tmp_path: Path) -> None:
    rig = load_rig(name)
    clip = _clip(rig, 120, seed=len(name))
    path = tmp_path / f"{name}.bvh"
    write_bvh(path, rig, clip, fps=60)
    parsed = Bvh(path.read_text())

    names = parsed.get_joints_names()
    assert names == [rig.joints[j] for j in depth_first(rig)]
    assert set(names) == set(rig.joints) and len(names) == 18 + 30     # LOA1's and the fingers
    for joint in names:
        j = rig.index(joint)
        parent = parsed.joint_parent(joint)
        assert (parent.name if parent is not None else None) == (
            rig.joints[rig.parents[j]] if rig.parents[j] >= 0 else None)
        # the root's OFFSET is zero: its position channels carry the absolute position
        expected = rig.offsets[j] if j else np.zeros(3)
        assert np.allclose(parsed.joint_offset(joint), expected, atol=1e-6)
        want = (["Xposition", "Yposition", "Zposition"] if j == 0 else []) + \
            ["Zrotation", "Xrotation", "Yrotation"]
        assert parsed.joint_channels(joint) == want
    assert parsed.get_joint("HumanoidRoot").value[0] == "ROOT"
    assert parsed.nframes == 120 and len(parsed.frames) == 120
    assert all(len(row) == 6 + 3 * (18 + 30 - 1) for row in parsed.frames)
    assert parsed.frame_time == pytest.approx(1 / 60, rel=1e-9)
    sites = parsed.search("End", "Site")
    assert len(sites) == 3 + 10        # head, toes and fingertips: with fingers a wrist is no leaf
    for leaf, tip in enumerate(rig.end_sites):
        if tip is not None and not rig.children(leaf):     # each End Site hangs under its leaf joint
            (site,) = [s for s in sites if s.parent.name == rig.joints[leaf]]
            assert np.allclose([float(v) for v in site["OFFSET"]], tip)

    decoded_names, decoded = _decode_positions(parsed)
    ours = joint_positions(rig, clip)
    order = [rig.index(n) for n in decoded_names]
    err = np.linalg.norm(decoded - ours[:, order], axis=-1)
    assert err.max() < 1 * MM, f"{err.max() * 1e3:.4f} mm"
    for wrist in ("l_wrist", "r_wrist"):
        k = decoded_names.index(wrist)
        assert np.linalg.norm(decoded[:, k] - ours[:, rig.index(wrist)], axis=-1).max() < 1 * MM


def test_gimbal_lock_rotations_round_trip() -> None:
    """Rotations at X = +-90 degrees (ZXY gimbal lock) still decode to the same pose."""
    rig = load_rig("adult")
    clip = rest_pose(rig, (4,))
    rot = clip.rotations.copy()
    half = np.sqrt(0.5)
    for f, sign in enumerate((1, -1, 1, -1)):
        for j in (rig.index("r_shoulder"), rig.index("vl5"), rig.index("l_shoulder")):
            rot[f, j] = [sign * half, 0.0, 0.0, half]          # 90 degrees about X
        rot[f, rig.index("l_elbow")] = [0.5, 0.5 * sign, 0.5, 0.5]  # another X = +-90 case
    clip = Pose(clip.root_position, rot)
    parsed = Bvh(bvh_text(rig, clip, 30))
    names, decoded = _decode_positions(parsed)
    ours = joint_positions(rig, clip)[:, [rig.index(n) for n in names]]
    assert np.abs(decoded - ours).max() < 1e-5


def test_file_object_single_pose_and_header() -> None:
    rig = load_rig("child")
    out = io.StringIO()
    write_bvh(out, rig, rest_pose(rig), fps=120)
    text = out.getvalue()
    assert text.startswith("HIERARCHY\nROOT HumanoidRoot\n")
    assert "MOTION\nFrames: 1\nFrame Time: 0.008333333333\n" in text
    motion = text.split("Frame Time: ")[1].splitlines()[1]
    values = [float(v) for v in motion.split()]
    assert values[:3] == pytest.approx(rig.offsets[0])
    assert values[3:] == [0.0] * 3 * len(rig)
    assert "-0.0" not in motion


def test_rejects_bad_input() -> None:
    rig = load_rig("adult")
    with pytest.raises(ValueError):
        bvh_text(rig, rest_pose(rig, (3,)), fps=0)
    with pytest.raises(ValueError):
        bvh_text(rig, rest_pose(rig, (3, 2)), fps=60)
    other = Pose(np.zeros((2, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (2, 17, 1)))
    with pytest.raises(ValueError):
        bvh_text(rig, other, fps=60)


def test_many_frames_are_written_whole() -> None:
    rig = load_rig("tall")
    clip = _clip(rig, 3000, seed=4)
    text = bvh_text(rig, clip, fps=120)
    body = text.split("Frame Time: ")[1].splitlines()[1:]
    assert len(body) == 3000
    first = np.array(body[0].split(), dtype=float)
    assert first[:3] == pytest.approx(clip.root_position[0], abs=1e-6)
