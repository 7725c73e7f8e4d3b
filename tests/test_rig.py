"""live.body.rig: bundled rigs, strict validation of rig files, quaternion helpers, FK."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from live.body.rig import (
    FINGER_JOINTS,
    FINGER_UNITY,
    LOA1_JOINTS,
    LOA1_PARENT,
    LOA2_HAND_JOINTS,
    LOA2_HAND_PARENT,
    Pose,
    forward_kinematics,
    joint_positions,
    list_rigs,
    rest_pose,
    rigs_dir,
    stack_poses,
)
from live.body.rigs import load_rig
from live.body.rotations import quat_from_rotvec, quat_multiply
from live.errors import LiveMotionError, RigError

BAD = Path(__file__).parent / "data" / "rigs"
RIGS = ("adult", "child", "tall")
HEIGHTS = {"adult": (1.70, 1.80), "child": (1.10, 1.30), "tall": (1.90, 2.00)}
# docs/DESIGN.md §5.1: LOA1 joint -> Unity HumanBodyBones.
UNITY = {
    "HumanoidRoot": None, "sacroiliac": "Hips", "vl5": "Spine", "skullbase": "Head",
    "l_shoulder": "LeftUpperArm", "l_elbow": "LeftLowerArm", "l_wrist": "LeftHand",
    "r_shoulder": "RightUpperArm", "r_elbow": "RightLowerArm", "r_wrist": "RightHand",
    "l_hip": "LeftUpperLeg", "l_knee": "LeftLowerLeg", "l_ankle": "LeftFoot", "l_midtarsal": "LeftToes",
    "r_hip": "RightUpperLeg", "r_knee": "RightLowerLeg", "r_ankle": "RightFoot", "r_midtarsal": "RightToes",
}
JOINTS = len(LOA1_JOINTS) + len(FINGER_JOINTS)     # the bundled rigs: LOA1's 18 and LOA2's 30 fingers


# --- bundled rigs --------------------------------------------------------------

def test_list_rigs_has_the_three_sizes() -> None:
    assert set(RIGS) <= set(list_rigs())
    assert rigs_dir().is_dir()


@pytest.mark.parametrize("name", RIGS)
def test_rig_is_loa1(name: str) -> None:
    """LOA1's 18 joints first, in their order, then LOA2's 30 finger joints."""
    rig = load_rig(name)
    assert rig.name == name
    assert len(rig) == 48 == JOINTS and rig.joints == LOA2_HAND_JOINTS and rig.has_fingers
    assert rig.joints[:18] == LOA1_JOINTS and rig.joints[18:] == FINGER_JOINTS
    assert rig.joints[0] == "HumanoidRoot" and rig.parents[0] == -1
    for i, parent in enumerate(rig.parents[1:], start=1):
        assert 0 <= parent < i                       # parents before children
        assert rig.joints[parent] == LOA2_HAND_PARENT[rig.joints[i]]
        if i < 18:
            assert rig.joints[parent] == LOA1_PARENT[rig.joints[i]]
    assert rig.offsets.shape == (48, 3) and np.isfinite(rig.offsets).all()
    assert rig.index("l_wrist") == LOA1_JOINTS.index("l_wrist")


@pytest.mark.parametrize("name", RIGS)
def test_unity_bones_follow_design(name: str) -> None:
    rig = load_rig(name)
    assert dict(zip(rig.joints, rig.unity_bones, strict=True)) == {**UNITY, **FINGER_UNITY}
    assert len(FINGER_UNITY) == 30 and len(set(FINGER_UNITY.values())) == 30


@pytest.mark.parametrize("name", RIGS)
def test_t_pose_arms_horizontal_along_x(name: str) -> None:
    rig = load_rig(name)
    pos = rig.rest_positions
    for side, sign in (("l", 1.0), ("r", -1.0)):
        chain = [pos[rig.index(f"{side}_{j}")] for j in ("shoulder", "elbow", "wrist")]
        chain.append(rig.end_site_positions[rig.index(f"{side}_wrist")])
        chain = np.array(chain)
        assert np.allclose(chain[:, 1], chain[0, 1]), "arm not horizontal"
        assert np.allclose(chain[:, 2], chain[0, 2]), "arm not along X"
        assert (np.diff(chain[:, 0]) * sign > 0.05).all()   # outward, each bone > 5 cm
        assert chain[0, 0] * sign > 0.05                     # +X is the character's left
    assert np.allclose(rig.shoulder("left") * [-1, 1, 1], rig.shoulder("right"))


@pytest.mark.parametrize("name", RIGS)
def test_feet_on_the_floor_and_plausible_size(name: str) -> None:
    rig = load_rig(name)
    tips = rig.end_site_positions
    for toe in ("l_midtarsal", "r_midtarsal"):
        assert tips[rig.index(toe)][1] == pytest.approx(0.0, abs=1e-9)
    every = np.vstack([rig.rest_positions, *tips.values()])
    assert every[:, 1].min() == pytest.approx(0.0, abs=1e-9)
    lo, hi = HEIGHTS[name]
    assert lo <= rig.height <= hi
    head_top = tips[rig.index("skullbase")]
    assert head_top[1] == pytest.approx(rig.height)
    # Arm span about the height (fingertip to fingertip).
    span = tips[rig.index("l_wrist")][0] - tips[rig.index("r_wrist")][0]
    assert 0.95 * rig.height <= span <= 1.08 * rig.height
    # Toes point to the front (+Z).
    assert tips[rig.index("l_midtarsal")][2] > rig.rest_positions[rig.index("l_ankle")][2]


def test_sizes_are_ordered() -> None:
    child, adult, tall = (load_rig(n) for n in ("child", "adult", "tall"))
    assert child.height < adult.height < tall.height
    assert child.arm_length("right") < adult.arm_length("right") < tall.arm_length("right")
    assert adult.arm_length("left") == pytest.approx(
        adult.upper_arm_length("l") + adult.forearm_length("l"))


def test_load_by_path_matches_name(tmp_path: Path) -> None:
    by_name = load_rig("adult")
    by_path = load_rig(rigs_dir() / "adult.yaml")
    by_str = load_rig(str(rigs_dir() / "adult.yaml"))
    for rig in (by_path, by_str):
        assert np.array_equal(rig.offsets, by_name.offsets)
        assert rig.end_sites == by_name.end_sites
    copy = tmp_path / "mine.yml"
    copy.write_text((rigs_dir() / "child.yaml").read_text())
    assert load_rig(copy).height == pytest.approx(load_rig("child").height)


def test_joint_order_in_the_file_does_not_matter(tmp_path: Path) -> None:
    doc = yaml.safe_load((rigs_dir() / "tall.yaml").read_text())
    doc["joints"].reverse()
    path = tmp_path / "reversed.yaml"
    path.write_text(yaml.safe_dump(doc))
    rig = load_rig(path)
    assert rig.joints == LOA2_HAND_JOINTS
    assert np.array_equal(rig.offsets, load_rig("tall").offsets)


def test_a_rig_without_fingers_is_loa1_and_a_few_fingers_are_refused(tmp_path: Path) -> None:
    """A user's LOA1 rig file (18 joints, as before LOA2's fingers) still loads;
    fingers are all 30 or none."""
    doc = yaml.safe_load((rigs_dir() / "adult.yaml").read_text())
    bare = dict(doc, joints=[j for j in doc["joints"] if j["name"] in LOA1_JOINTS])
    path = tmp_path / "loa1.yaml"
    path.write_text(yaml.safe_dump(bare))
    rig = load_rig(path)
    assert rig.joints == LOA1_JOINTS and len(rig) == 18 and not rig.has_fingers
    assert np.array_equal(rig.offsets, load_rig("adult").offsets[:18])
    some = dict(doc, joints=[j for j in doc["joints"] if j["name"] != "r_pinky3"])
    path.write_text(yaml.safe_dump(some))
    assert "r_pinky3" in _one_line_error(path)


# --- bad rig files -------------------------------------------------------------

def _one_line_error(path: Path | str) -> str:
    with pytest.raises(RigError) as info:
        load_rig(path)
    message = str(info.value)
    assert "\n" not in message
    assert isinstance(info.value, ValueError) and isinstance(info.value, LiveMotionError)
    return message


@pytest.mark.parametrize(("fixture", "words"), [
    ("missing_joint.yaml", ["missing joint l_knee"]),
    ("cycle.yaml", ["cycle", "l_knee", "l_ankle"]),
    ("non_number.yaml", ["l_elbow", "offset", "finite numbers", "thirty"]),
])
def test_bad_rig_fixtures(fixture: str, words: list[str]) -> None:
    message = _one_line_error(BAD / fixture)
    assert message.startswith(str(BAD / fixture) + ": ")
    for word in words:
        assert word in message


def _edit(tmp_path: Path, change) -> Path:
    doc = yaml.safe_load((rigs_dir() / "adult.yaml").read_text())
    change(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


def _joint(doc: dict, name: str) -> dict:
    return next(j for j in doc["joints"] if j["name"] == name)


@pytest.mark.parametrize(("change", "words"), [
    (lambda d: _joint(d, "l_hip").update(offset=[0.1, float("nan"), 0.0]), ["l_hip", "finite"]),
    (lambda d: _joint(d, "l_hip").update(offset=[0.1, 0.2]), ["l_hip", "3 finite"]),
    (lambda d: _joint(d, "l_hip").update(offset=[True, 0.0, 0.0]), ["l_hip", "offset"]),
    (lambda d: _joint(d, "vl5").update(parent="l_hip"), ["vl5", "parent must be sacroiliac"]),
    (lambda d: _joint(d, "vl5").update(parent="chest"), ["vl5", "'chest'", "not a joint"]),
    (lambda d: _joint(d, "sacroiliac").update(parent=None), ["one joint, HumanoidRoot"]),
    (lambda d: d["joints"].append({"name": "l_finger", "parent": "l_wrist", "offset": [0, 0, 0]}),
     ["unknown joint 'l_finger'"]),
    (lambda d: d["joints"].append(dict(_joint(d, "vl5"))), ["vl5", "twice"]),
    (lambda d: _joint(d, "l_wrist").pop("end_site"), ["l_wrist", "end_site"]),
    (lambda d: _joint(d, "l_elbow").update(end_site=[0, 0, 0]), ["l_elbow", "only leaves"]),
    (lambda d: _joint(d, "l_elbow").update(unity="LeftForeArm"), ["LeftForeArm", "HumanBodyBones"]),
    (lambda d: _joint(d, "r_elbow").update(unity="LeftLowerArm"), ["LeftLowerArm", "two joints"]),
    (lambda d: _joint(d, "l_wrist").update(offset=[0.001, 0, 0]), ["l_wrist", "1 cm"]),
    (lambda d: _joint(d, "l_wrist").update(colour="red"), ["l_wrist", "'colour'"]),
    (lambda d: d.update(scale=2), ["unknown key 'scale'"]),
    (lambda d: d.update(limits={"elbow_flexion_deg": [150, 0]}), ["elbow_flexion_deg"]),
    (lambda d: d.update(limits={"knee": [0, 1]}), ["limits", "'knee'"]),
    (lambda d: d.update(joints="many"), ["joints must be a list"]),
])
def test_bad_rig_documents(tmp_path: Path, change, words: list[str]) -> None:
    path = _edit(tmp_path, change)
    message = _one_line_error(path)
    assert message.startswith(f"{path}: ")
    for word in words:
        assert word in message, message


@pytest.mark.parametrize(("text", "words"), [
    ("joints: [\n  {name: a\n", ["bad.yaml", "line"]),
    ("- just\n- a list\n", ["bad.yaml", "top level"]),
    ("", ["bad.yaml", "top level"]),
])
def test_unparseable_rig_files(tmp_path: Path, text: str, words: list[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    message = _one_line_error(path)
    for word in words:
        assert word in message


def test_missing_file_and_unknown_name(tmp_path: Path) -> None:
    assert "cannot read" in _one_line_error(tmp_path / "nope.yaml")
    message = _one_line_error("giant")
    assert "unknown rig 'giant'" in message and "adult" in message


# --- quaternion helpers --------------------------------------------------------

def _same_rotation(q1: np.ndarray, q2: np.ndarray) -> bool:
    return bool(np.allclose(np.abs(np.sum(q1 * q2, axis=-1)), 1.0, atol=1e-9))


@pytest.mark.parametrize("count", [3, 5000])   # the small (einsum) and large paths
def test_quaternion_helpers_match_scipy(count: int) -> None:
    a = Rotation.random(count, random_state=1)
    b = Rotation.random(count, random_state=2)
    assert _same_rotation(quat_multiply(a.as_quat(), b.as_quat()), (a * b).as_quat())
    assert _same_rotation(quat_multiply(a.as_quat()[0], b.as_quat()), (a[0] * b).as_quat())
    v = np.random.default_rng(3).normal(size=(count, 3))
    assert _same_rotation(quat_from_rotvec(v), Rotation.from_rotvec(v).as_quat())


def test_rotvec_of_tiny_and_zero_angles() -> None:
    v = np.array([[0.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [0.0, 3e-7, 0.0]])
    assert np.allclose(quat_from_rotvec(v), Rotation.from_rotvec(v).as_quat(), atol=1e-15)


# --- poses and FK --------------------------------------------------------------

def test_pose_checks_shapes() -> None:
    with pytest.raises(ValueError):
        Pose(np.zeros(3), np.zeros((JOINTS, 3)))
    with pytest.raises(ValueError):
        Pose(np.zeros((4, 3)), np.zeros((5, JOINTS, 4)))
    pose = rest_pose(load_rig("adult"), (7,))
    assert pose.shape == (7,) and len(pose) == 7
    assert stack_poses([pose.frame(0), pose.frame(1)]).rotations.shape == (2, JOINTS, 4)


@pytest.mark.parametrize("name", RIGS)
def test_fk_of_rest_pose_is_rest_positions(name: str) -> None:
    rig = load_rig(name)
    pos, rot = forward_kinematics(rig, rest_pose(rig))
    assert np.allclose(pos, rig.rest_positions)
    assert np.allclose(rot, [0, 0, 0, 1])


def _reference_fk(rig, root: np.ndarray, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint by joint with scipy: world = parent * local, pos = parent + parent(offset)."""
    world: list[Rotation] = []
    pos = np.zeros((len(rig), 3))
    for j, p in enumerate(rig.parents):
        here = Rotation.from_quat(local[j])
        if p < 0:
            world.append(here)
            pos[j] = root
        else:
            world.append(world[p] * here)
            pos[j] = pos[p] + world[p].apply(np.array(rig.offsets[j]))
    return pos, np.array([w.as_quat() for w in world])


@pytest.mark.parametrize("frames", [(), (4,), (300,), (3, 5)])
def test_fk_matches_joint_by_joint_reference(frames: tuple[int, ...]) -> None:
    rig = load_rig("adult")
    count = int(np.prod(frames)) if frames else 1
    rng = np.random.default_rng(count)
    n = len(rig)
    local = Rotation.random(count * n, random_state=count).as_quat().reshape(frames + (n, 4))
    root = rng.normal(size=frames + (3,))
    pos, rot = forward_kinematics(rig, Pose(root, local))
    assert pos.shape == frames + (n, 3) and rot.shape == frames + (n, 4)
    flat_pos, flat_rot = pos.reshape(-1, n, 3), rot.reshape(-1, n, 4)
    flat_local, flat_root = local.reshape(-1, n, 4), root.reshape(-1, 3)
    for f in range(0, count, max(1, count // 7)):
        want_pos, want_rot = _reference_fk(rig, flat_root[f], flat_local[f])
        assert np.allclose(flat_pos[f], want_pos, atol=1e-12)
        assert _same_rotation(flat_rot[f], want_rot)
    assert np.allclose(joint_positions(rig, Pose(root, local)), pos)


def test_root_position_translates_everything() -> None:
    rig = load_rig("child")
    pose = rest_pose(rig)
    moved = Pose(pose.root_position + [0.5, 0.1, -2.0], pose.rotations)
    assert np.allclose(joint_positions(rig, moved), rig.rest_positions + [0.5, 0.1, -2.0])
