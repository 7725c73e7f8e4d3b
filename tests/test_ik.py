"""live.body.ik: reach, elbow limits, clamping, a natural and continuous elbow."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from live.body.ik import BodyTargets, reach_limits, reach_radius, rest_targets, solve_pose
from live.body.rig import Pose, joint_positions, rest_pose
from live.body.rigs import load_rig

RIGS = ("adult", "child", "tall")
SIDES = (("right", -1.0), ("left", 1.0))   # side, sign of x away from the midline
MM = 1e-3


def _shell(rng: np.random.Generator, rig, side: str, count: int, inset: float = 0.0) -> np.ndarray:
    """Random reachable wrist targets around the rest shoulder."""
    lo, hi = reach_limits(rig, side)
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return rig.shoulder(side) + n * rng.uniform(lo + inset, hi - inset, size=(count, 1))


def _expected(rig, target: np.ndarray, torso: np.ndarray, root: np.ndarray) -> np.ndarray:
    """Where a rest-frame target lands once vl5 turns by ``torso`` and the root moves."""
    vl5 = rig.rest_positions[rig.index("vl5")]
    return root - rig.offsets[0] + vl5 + Rotation.from_rotvec(torso).apply(target - vl5)


def _flexion(pos: np.ndarray, rig, side: str) -> np.ndarray:
    s, e, w = (pos[..., rig.joint(side, j), :] for j in ("shoulder", "elbow", "wrist"))
    u, f = e - s, w - e
    cos = np.sum(u * f, -1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(f, axis=-1)
    return np.arccos(np.clip(cos, -1.0, 1.0))


@pytest.mark.parametrize("name", RIGS)
def test_rest_targets_give_the_t_pose(name: str) -> None:
    rig = load_rig(name)
    pose = solve_pose(rig, rest_targets(rig))
    assert np.allclose(pose.rotations, rest_pose(rig).rotations, atol=1e-7)
    assert np.allclose(pose.root_position, rig.offsets[0])


@pytest.mark.parametrize("name", RIGS)
def test_random_reachable_targets_are_reached(name: str) -> None:
    rig = load_rig(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    count = 5000
    right, left = _shell(rng, rig, "right", count), _shell(rng, rig, "left", count)
    torso = rng.normal(size=(count, 3)) * 0.4
    root = rig.offsets[0] + rng.normal(size=(count, 3)) * 0.2
    pose = solve_pose(rig, BodyTargets(right, left, torso, rng.normal(size=(count, 3)) * 0.4), root)
    assert pose.rotations.shape == (count, len(rig), 4)     # every joint: the fingers at rest
    pos = joint_positions(rig, pose)
    for side, target in (("right", right), ("left", left)):
        err = np.linalg.norm(pos[:, rig.joint(side, "wrist")] - _expected(rig, target, torso, root), axis=1)
        assert err.max() < 1 * MM, f"{side}: {err.max() * 1e3:.4f} mm"
    assert np.allclose(pos[:, 0], root)


@pytest.mark.parametrize("name", RIGS)
@settings(max_examples=150, deadline=None)
@given(direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: sum(c * c for c in v) > 1e-3),
       fraction=st.floats(0, 1), torso=st.tuples(*[st.floats(-0.6, 0.6)] * 3))
def test_single_frame_targets_are_reached(name, direction, fraction, torso) -> None:
    rig = load_rig(name)
    lo, hi = reach_limits(rig, "right")
    n = np.array(direction) / np.linalg.norm(direction)
    target = rig.shoulder("right") + n * (lo + fraction * (hi - lo))
    torso = np.array(torso)
    pose = solve_pose(rig, BodyTargets(target, rig.wrist("left"), torso, np.zeros(3)))
    wrist = joint_positions(rig, pose)[rig.joint("right", "wrist")]
    assert np.linalg.norm(wrist - _expected(rig, target, torso, rig.offsets[0])) < 1 * MM


@pytest.mark.parametrize("name", RIGS)
def test_elbow_stays_within_its_limits_and_never_hyperextends(name: str) -> None:
    rig = load_rig(name)
    lo, hi = rig.elbow_flexion
    rng = np.random.default_rng(7)
    count = 4000
    # Reachable and unreachable targets alike: near the shoulder and far away.
    wild = rig.shoulder("right") + rng.normal(size=(count, 3)) * rng.choice([0.05, 0.3, 3.0], (count, 1))
    zero = np.zeros((count, 3))
    pose = solve_pose(rig, BodyTargets(wild, wild * [-1, 1, 1], zero, zero))
    pos = joint_positions(rig, pose)
    for side, _ in SIDES:
        flex = _flexion(pos, rig, side)
        assert flex.min() >= lo - 1e-6 and flex.max() <= hi + 1e-6
        # The elbow is a hinge about its rest axis (vertical in the T-pose), and
        # turns only the way that brings the forearm to the front at rest.
        elbow = pose.rotations[:, rig.joint(side, "elbow")]
        u0 = rig.offsets[rig.joint(side, "elbow")]
        hinge = np.cross(u0, [0.0, 0.0, 1.0])
        hinge /= np.linalg.norm(hinge)
        assert np.allclose(np.cross(elbow[:, :3], hinge), 0.0, atol=1e-9)
        signed = 2 * np.arctan2(elbow[:, :3] @ hinge, elbow[:, 3])
        assert signed.min() >= lo - 1e-6 and signed.max() <= hi + 1e-6
        assert np.allclose(signed, flex, atol=1e-5)


@pytest.mark.parametrize("name", RIGS)
def test_unreachable_targets_are_brought_to_the_boundary(name: str) -> None:
    rig = load_rig(name)
    rng = np.random.default_rng(11)
    shoulder = rig.shoulder("right")
    lo, hi = reach_limits(rig, "right")
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for scale, want in ((1.5, hi), (40.0, hi), (1e6, hi), (0.1, lo), (1e-7, lo)):
        target = shoulder + n * hi * scale
        zero = np.zeros_like(target)
        pose = solve_pose(rig, BodyTargets(target, rig.wrist("left") + zero, zero, zero))
        assert np.isfinite(pose.rotations).all()
        wrist = joint_positions(rig, pose)[:, rig.joint("right", "wrist")]
        assert np.allclose(wrist, shoulder + n * want, atol=1e-6), scale
    # A target exactly on the shoulder has no direction: the arm keeps its rest line.
    pose = solve_pose(rig, BodyTargets(shoulder, rig.wrist("left"), np.zeros(3), np.zeros(3)))
    wrist = joint_positions(rig, pose)[rig.joint("right", "wrist")]
    assert np.isfinite(wrist).all()
    assert np.allclose(wrist, shoulder + (rig.wrist("right") - shoulder) / rig.arm_length("r") * lo)


def test_reach_radius_scales_with_the_arm() -> None:
    for name in RIGS:
        rig = load_rig(name)
        assert reach_radius(rig, "right", 1.0) == pytest.approx(rig.arm_length("right"))
        assert reach_radius(rig, "left", 0.9) == pytest.approx(0.9 * rig.arm_length("left"))
        lo, hi = reach_limits(rig, "left")
        assert 0.2 * hi < lo < 0.4 * hi          # ~150 degrees of flexion
    assert reach_radius(load_rig("child"), "r", 1) < reach_radius(load_rig("tall"), "r", 1)


def test_legs_and_wrists_stay_at_rest_and_spine_turns_directly() -> None:
    rig = load_rig("adult")
    torso, head = np.array([0.1, -0.2, 0.05]), np.array([0.0, 0.3, -0.1])
    target = rig.shoulder("right") + [0.05, -0.1, 0.35]
    pose = solve_pose(rig, BodyTargets(target, rig.wrist("left") - [0.1, 0.2, -0.1], torso, head))
    for joint in ("HumanoidRoot", "sacroiliac", "l_hip", "l_knee", "l_ankle", "l_midtarsal",
                  "r_hip", "r_knee", "r_ankle", "r_midtarsal", "l_wrist", "r_wrist"):
        assert np.allclose(pose.rotations[rig.index(joint)], [0, 0, 0, 1])
    for joint, vec in (("vl5", torso), ("skullbase", head)):
        got = Rotation.from_quat(pose.rotations[rig.index(joint)])
        assert np.allclose(got.as_rotvec(), vec)


def test_batch_equals_frame_by_frame_and_broadcasts_root() -> None:
    rig = load_rig("tall")
    rng = np.random.default_rng(5)
    shape = (6, 4)
    t = BodyTargets(_shell(rng, rig, "right", 24).reshape(shape + (3,)),
                    _shell(rng, rig, "left", 24).reshape(shape + (3,)),
                    rng.normal(size=shape + (3,)) * 0.2, rng.normal(size=shape + (3,)) * 0.2)
    batch = solve_pose(rig, t, root_position=np.array([0.0, 1.0, 0.5]))
    assert batch.rotations.shape == shape + (len(rig), 4) and batch.root_position.shape == shape + (3,)
    for i, j in ((0, 0), (3, 2), (5, 3)):
        one = solve_pose(rig, BodyTargets(t.right_wrist[i, j], t.left_wrist[i, j], t.torso[i, j],
                                          t.head[i, j]), np.array([0.0, 1.0, 0.5]))
        assert np.allclose(one.rotations, batch.rotations[i, j], atol=1e-12)
        assert isinstance(one, Pose) and one.shape == ()


def test_arms_mirror_each_other() -> None:
    rig = load_rig("adult")
    rng = np.random.default_rng(9)
    right = _shell(rng, rig, "right", 300)
    mirror = np.array([-1.0, 1.0, 1.0])
    zero = np.zeros_like(right)
    pos = joint_positions(rig, solve_pose(rig, BodyTargets(right, right * mirror, zero, zero)))
    for joint in ("elbow", "wrist"):
        assert np.allclose(pos[:, rig.joint("right", joint)] * mirror, pos[:, rig.joint("left", joint)])


@pytest.mark.parametrize("name", RIGS)
def test_elbow_hangs_down_for_targets_in_front(name: str) -> None:
    """Over the planner's working volume in front of each shoulder the elbow
    leans below the shoulder-wrist line, or out to the side where hanging down
    would put it into the chest (the contact check's swivel, targets across
    the body), and outward for targets straight ahead."""
    rig = load_rig(name)
    for side, out in SIDES:
        reach = rig.arm_length(side)
        grid = np.stack(np.meshgrid(np.linspace(-0.4, 0.4, 9), np.linspace(-0.7, 0.7, 9),
                                    np.linspace(0.35, 0.8, 4), indexing="ij"), -1).reshape(-1, 3)
        grid = grid[np.linalg.norm(grid, axis=1) < 0.95] * reach
        target = rig.shoulder(side) + grid
        zero = np.zeros_like(target)
        pos = joint_positions(rig, solve_pose(rig, BodyTargets(target, target, zero, zero)))
        elbow = pos[:, rig.joint(side, "elbow")] - rig.shoulder(side)
        n = grid / np.linalg.norm(grid, axis=1, keepdims=True)
        lean = elbow - np.sum(elbow * n, axis=1, keepdims=True) * n
        lean /= np.linalg.norm(lean, axis=1, keepdims=True)
        down, side_out = -lean[:, 1] > 0.2, lean[:, 0] * out > 0.6
        assert (down | side_out).all(), "elbow above the shoulder-wrist line, not out"
        assert (down[grid[:, 0] * out > 0.15 * reach]).all(), "elbow raised outside the chest"
        ahead = np.abs(grid[:, 0]) < 0.15 * reach
        assert (lean[ahead, 0] * out > 0.0).all(), "elbow tucked inward"


@pytest.mark.parametrize("name", RIGS)
def test_elbow_moves_continuously_with_the_target(name: str) -> None:
    """1 mm target steps anywhere in reach (away from the field's one singular
    direction, overhead and behind) move the elbow by at most 2 cm; a flip of
    the swivel would move it by tens of centimetres."""
    rig = load_rig(name)
    rng = np.random.default_rng(3)
    for side, out in SIDES:
        count = 20000
        start = _shell(rng, rig, side, count, inset=0.005)
        step = rng.normal(size=(count, 3))
        step *= MM / np.linalg.norm(step, axis=1, keepdims=True)
        singular = np.array([-0.3 * out, 1.0, -0.4]) / np.linalg.norm([0.3, 1.0, 0.4])
        n = start - rig.shoulder(side)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        keep = n @ singular < np.cos(np.radians(20))
        zero = np.zeros_like(start)
        elbows = [joint_positions(rig, solve_pose(rig, BodyTargets(t, t, zero, zero)))
                  [:, rig.joint(side, "elbow")] for t in (start, start + step)]
        jump = np.linalg.norm(elbows[1] - elbows[0], axis=1)[keep]
        assert jump.max() < 20 * MM


@pytest.mark.parametrize("name", RIGS)
def test_elbow_is_smooth_along_a_conducting_path(name: str) -> None:
    """A figure-eight in the vertical plane in front of the right shoulder,
    sampled every ~1 mm, then swept across the body: no sudden elbow jumps."""
    rig = load_rig(name)
    reach = rig.arm_length("right")
    t = np.linspace(0, 2 * np.pi, 4000)
    path = np.stack([0.35 * np.sin(t), 0.5 * np.sin(2 * t), 0.55 + 0.1 * np.cos(t)], -1) * reach
    target = rig.shoulder("right") + path
    zero = np.zeros_like(target)
    pos = joint_positions(rig, solve_pose(rig, BodyTargets(target, rig.wrist("left") + zero, zero, zero)))
    elbow = pos[:, rig.joint("right", "elbow")]
    steps = np.linalg.norm(np.diff(target, axis=0), axis=1)
    jumps = np.linalg.norm(np.diff(elbow, axis=0), axis=1)
    assert steps.max() < 2 * MM
    assert (jumps < 5 * steps + 1e-9).all(), f"max ratio {np.max(jumps / steps):.1f}"
    assert np.linalg.norm(pos[:, rig.joint("right", "wrist")] - target, axis=1).max() < MM


@pytest.mark.parametrize("name", RIGS)
def test_one_frame_equals_the_same_frame_solved_among_many(name: str) -> None:
    """A single frame (the live frame thread's call) gets the pose the same
    frame gets in a batch, on a real piece's targets (the elbow swivel at
    work near the chest) and on random ones in and out of reach."""
    from tests.support.motion_support import planned
    P = planned("reel", name)
    t = P.plan.sample_many(np.linspace(0.0, P.song.duration_s, 400))
    rng = np.random.default_rng(13)
    wild = rng.normal(size=(200, 2, 3)) * rng.choice([0.05, 0.4, 3.0], (200, 1, 1))
    right = np.concatenate([t.right_wrist, P.rig.shoulder("right") + wild[:, 0]])
    left = np.concatenate([t.left_wrist, P.rig.shoulder("left") + wild[:, 1]])
    zero = np.zeros_like(right)
    batch = solve_pose(P.rig, BodyTargets(right, left, zero, zero))
    turned = 0
    for k in range(len(right)):
        one = solve_pose(P.rig, BodyTargets(right[k], left[k], zero[k], zero[k]))
        assert np.allclose(one.rotations, batch.rotations[k], atol=1e-12), k
    from live.body.ik import elbow_turns
    turned = int(np.count_nonzero(np.abs(elbow_turns(P.rig, BodyTargets(right, left, zero, zero)))
                                  > 0.05))
    assert turned > 20           # the swivel's path is exercised
