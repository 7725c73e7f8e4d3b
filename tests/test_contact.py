"""live.body.contact: capsule distances, and an arm that never enters the body."""
from __future__ import annotations

import numpy as np
import pytest

from live.body.contact import arm_penetration, segment_distance
from live.body.rigs import load_rig
from tests.support.motion_support import DEPTH_LIMIT, worst_depth


def _brute(p0, p1, q0, q1, k=301):
    s = np.linspace(0.0, 1.0, k)
    a = p0 + np.outer(s, p1 - p0)
    b = q0 + np.outer(s, q1 - q0)
    return np.min(np.linalg.norm(a[:, None] - b[None], axis=-1))


def test_segment_distance_known_cases():
    o, x, y, z = np.zeros(3), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]
    assert segment_distance(o, x, z, z + x) == pytest.approx(1.0)            # parallel
    assert segment_distance(o, x, y + 0.5 * x, -y + 0.5 * x) == pytest.approx(0.0)   # crossing
    assert segment_distance(o, x, 2 * x + y, 3 * x + y) == pytest.approx(np.sqrt(2.0))  # ends
    assert segment_distance(o, o, y, y) == pytest.approx(1.0)               # two points
    assert segment_distance(o, x, 0.5 * x + z, 0.5 * x + z) == pytest.approx(1.0)  # point-segment


def test_segment_distance_matches_brute_force_vectorised():
    rng = np.random.default_rng(7)
    p0, p1, q0, q1 = rng.normal(size=(4, 60, 3))
    q1[:10] = q0[:10] + 0.3 * (p1[:10] - p0[:10])      # some parallel pairs
    fast = segment_distance(p0, p1, q0, q1)
    slow = np.array([_brute(*v) for v in zip(p0, p1, q0, q1, strict=True)])
    assert np.all(fast <= slow + 1e-9)                  # never more than a sampled distance
    assert np.allclose(fast, slow, atol=1e-2)


@pytest.mark.parametrize("name", ["adult", "child", "tall"])
def test_body_volume_scales_with_the_rig_and_the_rest_pose_is_clear(name):
    from live.body.ik import rest_targets, solve_pose
    from live.body.rig import forward_kinematics
    rig = load_rig(name)
    v = rig.volume
    assert 0.05 * rig.height < v.torso_radius < 0.1 * rig.height
    assert v.hand_radius < v.forearm_radius < v.upper_arm_radius < v.torso_radius
    fk = forward_kinematics(rig, solve_pose(rig, rest_targets(rig)))
    assert arm_penetration(rig, fk.positions, fk.rotations) < 0.0


def test_a_hand_on_the_chest_is_a_contact():
    from live.body.ik import BodyTargets, solve_pose
    from live.body.rig import forward_kinematics
    rig = load_rig("adult")
    chest = 0.5 * (rig.shoulder("right") + rig.shoulder("left")) - np.array([0.0, 0.1, 0.0])
    zero = np.zeros(3)
    fk = forward_kinematics(rig, solve_pose(rig, BodyTargets(chest, rig.wrist("left"), zero, zero)))
    assert arm_penetration(rig, fk.positions, fk.rotations) > 0.05


PRESETS = (None, "e1", "e2", "large_l1", "small_l1", "classical", "country", "jazz", "auto")


@pytest.mark.parametrize("piece", ["demo", "folk", "reel", "drums"])
@pytest.mark.parametrize("preset", PRESETS)
def test_no_arm_enters_the_body_or_the_other_arm_with_any_preset(piece, preset):
    depth = worst_depth(piece, "adult", preset)
    assert depth.max() < DEPTH_LIMIT, f"{depth.max() * 100:.1f} cm at frame {depth.argmax()}"


@pytest.mark.parametrize("piece", ["demo", "reel", "drums"])
@pytest.mark.parametrize("rig", ["child", "tall"])
def test_no_arm_enters_the_body_on_every_rig(piece, rig):
    depth = worst_depth(piece, rig, None)
    assert depth.max() < DEPTH_LIMIT, f"{depth.max() * 100:.1f} cm at frame {depth.argmax()}"


def test_body_volume_is_rig_data_derived_when_absent(tmp_path):
    from pathlib import Path

    from live.errors import RigError
    text = Path(load_rig("adult").source).read_text()
    start, end = text.index("body:\n"), text.index("joints:\n")
    bare = tmp_path / "bare.yaml"
    bare.write_text(text[:start] + text[end:])
    given, derived = load_rig("adult").volume, load_rig(bare).volume
    for key in ("torso_radius", "head_radius", "upper_arm_radius", "forearm_radius", "hand_radius"):
        assert getattr(derived, key) == pytest.approx(getattr(given, key), abs=6e-4)
    partial = tmp_path / "partial.yaml"
    partial.write_text(text[:start] + "body:\n  torso_radius: 0.2\n" + text[end:])
    assert load_rig(partial).volume.torso_radius == 0.2
    assert load_rig(partial).volume.head_radius == pytest.approx(derived.head_radius)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text[:start] + "body:\n  torso_radius: -1\n" + text[end:])
    with pytest.raises(RigError, match="torso_radius"):
        load_rig(bad)
