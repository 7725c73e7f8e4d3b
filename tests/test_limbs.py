"""Fingers and legs after the IK (live/motion/layers.py, live/body/limbs.py):
on real music, on every rig and the bundled VRM."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from bvh import Bvh
from scipy.spatial.transform import Rotation

from live.body.rig import DIGITS, FINGER_JOINTS, FINGER_UNITY, forward_kinematics
from live.body.rigs import load_rig
from live.motion.layers import limb_rows
from live.motion.planner import plan_song
from live.output.vmc import VmcEncoder
from live.render.bvh import write_bvh
from live.render.offline import render_plan
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.avatar_files import sent_bones
from tests.support.motion_support import config, planned, song

RIGS = ("adult", "child", "tall", "live/data/avatar.vrm")
PIECES = ("folk", "reel")
SLIP_MM = 5.0


def _render(piece: str, rig: str):
    p = planned(piece, rig)
    times = np.arange(0.0, p.song.duration_s + 4.0, 1.0 / 30.0)
    return p, render_plan(p.plan, p.rig, times)


def _bend_deg(rot: np.ndarray) -> np.ndarray:
    return np.degrees(2.0 * np.arccos(np.clip(np.abs(rot[..., 3]), 0.0, 1.0)))


@pytest.mark.parametrize("rig_name", RIGS)
def test_finger_bones_have_real_rest_positions(rig_name):
    rig = load_rig(rig_name)
    assert rig.has_fingers and rig.joints[18:] == FINGER_JOINTS
    for j in FINGER_JOINTS:
        assert np.linalg.norm(rig.offsets[rig.index(j)]) > 0.005, j
    bones = sent_bones(rig)
    for j in FINGER_JOINTS:
        assert np.linalg.norm(bones[FINGER_UNITY[j]][:3]) > 0.005


@pytest.mark.parametrize("piece", PIECES)
@pytest.mark.parametrize("rig_name", RIGS)
def test_fingers_bend_10_to_60_degrees_and_never_touch(piece, rig_name):
    p, r = _render(piece, rig_name)
    rig = p.rig
    fk = forward_kinematics(rig, r.pose)
    for s in "rl":
        means = []
        tips = []
        for d in DIGITS:
            js = [rig.index(f"{s}_{d}{k}") for k in (1, 2, 3)]
            means.append(_bend_deg(r.pose.rotations[:, js]).mean(axis=1))
            end = js[2]
            tips.append(fk.positions[:, end] + Rotation.from_quat(fk.rotations[:, end]).apply(
                np.asarray(rig.end_sites[end])))
        means = np.array(means)
        assert means.min() >= 10.0 and means.max() <= 60.0
        assert np.ptp(means, axis=1).max() >= 5.0       # the shapes change through the piece
        hand = float(np.linalg.norm(rig.end_sites[rig.index(f"{s}_wrist")]))
        for i in range(5):
            for k in range(i + 1, 5):
                assert np.linalg.norm(tips[i] - tips[k], axis=1).min() > 0.06 * hand
        # no tip inside the palm: each stays a finger's thickness off the palm's
        # plane (wrist, index and pinky knuckles) wherever it is over the palm
        w = fk.positions[:, rig.index(f"{s}_wrist")]
        a = fk.positions[:, rig.index(f"{s}_index1")] - w
        b = fk.positions[:, rig.index(f"{s}_pinky1")] - w
        n = np.cross(a, b)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        n *= np.sign(np.einsum("fi,fi->f", n, np.cross(a, b)))[:, None]
        for tip in tips[1:]:
            rel = tip - w
            along = np.einsum("fi,fi->f", rel, a) / np.einsum("fi,fi->f", a, a)
            over = (along > 0.0) & (along < 0.9)
            depth = np.abs(np.einsum("fi,fi->f", rel, n))
            assert (depth[over] > 0.05 * hand).all()


@pytest.mark.parametrize("rig_name", RIGS)
def test_feet_stay_planted_while_the_hips_shift(rig_name):
    p, r = _render("reel", rig_name)
    rig = p.rig
    hips = r.positions[:, rig.index("sacroiliac")]
    shift = hips[:, 0] - rig.rest_positions[rig.index("sacroiliac")][0]
    assert 0.015 <= np.abs(shift).max() <= 0.025          # about 2 cm over the loaded leg
    assert shift.max() > 0.015 and shift.min() < -0.015   # both legs carry it in turn
    for s in "lr":
        for j in ("ankle", "midtarsal"):
            at = r.positions[:, rig.index(f"{s}_{j}")]
            slip = np.linalg.norm(at - rig.rest_positions[rig.index(f"{s}_{j}")], axis=1)
            assert slip.max() * 1000.0 < SLIP_MM
        knee = _bend_deg(r.pose.rotations[:, rig.index(f"{s}_knee")])
        assert knee.max() > 3.0          # the free knee bends


def test_weight_shifts_rarely_at_phrase_boundaries():
    p, r = _render("folk", "adult")
    x = r.positions[:, p.rig.index("sacroiliac"), 0] - p.rig.rest_positions[1, 0]
    side = np.sign(x[np.abs(x) > 0.01])
    flips = np.flatnonzero(np.diff(side) != 0)
    minutes = r.times[-1] / 60.0
    assert 0 < len(flips) <= 6 * minutes


@pytest.mark.parametrize("shift_s", [8.0, 24.0])
def test_stance_and_curls_depend_on_time_differences_only(shift_s):
    """The same song with every onset 7.3 s later (the live daemon's clock is
    the file's plus its start offset) shifts its weight at the same segments
    and curls its fingers alike, at the shifted times."""
    offset = 7.3
    s, segs = song("folk")
    later = [replace(n, onset_s=n.onset_s + offset) for n in s.notes]
    segs2 = segment_notes(later, SegmentParams.from_config(config()).for_notes(later))
    assert [(g.start, g.end) for g in segs2] == [(g.start, g.end) for g in segs]
    p = planned("folk", "adult", overrides=(("weight_shift_s", shift_s),))
    plan2 = plan_song(segs2, p.rig, p.params).idling_from(offset)   # the show starts later too
    sides = [q.weight_side for q in p.plan.plans]
    assert sides == [q.weight_side for q in plan2.plans] and len(set(sides)) == 2
    times = np.arange(-1.0, s.duration_s + 6.0, 1.0 / 30.0)
    nods = p.plan.sample_many(times).head[:, 0]
    nods2 = plan2.sample_many(times + offset).head[:, 0]
    assert np.allclose(nods, nods2, atol=1e-9)
    hands, legs, flags = limb_rows(p.rig, p.plan, times, nods)
    hands2, legs2, flags2 = limb_rows(p.rig, plan2, times + offset, nods2)
    assert (flags == 3).all() and (flags2 == 3).all()
    assert np.allclose(hands, hands2, atol=1e-9)
    assert np.allclose(legs, legs2, atol=1e-9)
    assert np.ptp(legs[:, 0]) > 0.03          # the hips went to both sides


def test_live_pose_equals_offline_with_limbs():
    from live.body.ik import solve_pose_rows
    from live.motion.layers import with_limbs
    p = planned("folk", "adult")
    times = np.array([3.0, 17.25, 40.5])
    r = render_plan(p.plan, p.rig, times)
    for k, t in enumerate(times):
        rows = p.plan.sample_rows(float(t))
        one = with_limbs(p.rig, p.plan, float(t), solve_pose_rows(p.rig, rows), rows[3][0])
        assert np.allclose(one.rotations, r.pose.rotations[k], atol=1e-9)
        assert np.allclose(one.root_position, r.pose.root_position[k], atol=1e-9)


def test_bvh_carries_fingers_and_legs(tmp_path):
    p, r = _render("folk", "adult")
    path = tmp_path / "limbs.bvh"
    write_bvh(path, p.rig, r.pose, 30.0)
    parsed = Bvh(path.read_text())
    names = parsed.get_joints_names()
    assert set(FINGER_JOINTS) <= set(names) and len(names) == len(p.rig)
    frame = len(r.times) // 2
    for j in ("r_index2", "l_knee", "r_hip"):
        got = [parsed.frame_joint_channel(frame, j, c) for c in ("Zrotation", "Xrotation", "Yrotation")]
        want = Rotation.from_quat(r.pose.rotations[frame, p.rig.index(j)]).as_euler("ZXY", degrees=True)
        assert np.allclose(got, want, atol=1e-3)


def test_vmc_sends_finger_and_leg_bones():
    from tests.support.oscwire import decode
    p, r = _render("folk", "adult")
    frame = len(r.times) // 2
    pose = r.pose.frame(frame)
    datagrams = VmcEncoder(p.rig).encode(pose, float(r.times[frame]))
    bones = {args[0]: args for d in datagrams for addr, _, args in decode(d)
             if addr == "/VMC/Ext/Bone/Pos"}
    for name in ("RightIndexProximal", "LeftThumbDistal", "RightLittleIntermediate",
                 "LeftUpperLeg", "RightLowerLeg", "LeftFoot", "RightToes"):
        assert name in bones and np.linalg.norm(bones[name][1:4]) > 0.005
    assert abs(bones["RightIndexIntermediate"][7]) < 0.9999   # bent, not the rest
    assert abs(bones["LeftLowerLeg"][7]) < 0.9999 or abs(bones["RightLowerLeg"][7]) < 0.9999
