"""live.body.vrm: VRM 0.x and 1.0 avatars as planning rigs, read with their own
proportions; broken files get one line. The expectations are computed here
from the file's JSON chunk directly (struct + json, no pygltflib)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh
from scipy.spatial.transform import Rotation

from live.body.rig import (
    FINGER_JOINTS,
    FINGER_UNITY,
    LOA1_JOINTS,
    LOA2_HAND_JOINTS,
    Pose,
    forward_kinematics,
    rest_pose,
)
from live.body.rigs import load_rig
from live.body.spine import carried_joints, spread
from live.cli import main
from live.config.loader import load_config
from live.errors import LiveMotionError, RigError
from live.runtime.band import PerformerSetup, build_performers
from tests.support.avatar_files import AVATAR, edited, read_glb, sent_bones, vrm1_copy, write_glb

# Node indices of the cryptovoxels humanoid (from its humanBones list).
HIPS, SPINE, HEAD = 1, 12, 42
L_UPPER_ARM, L_LOWER_ARM, L_HAND = 15, 16, 17
R_UPPER_ARM, R_LOWER_ARM, R_HAND = 47, 48, 49
L_FOOT, L_TOES = 4, 5


def world_positions(doc: dict) -> np.ndarray:
    """Node world positions, walking each node's parent chain with scipy (TRS only)."""
    nodes = doc["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    out = np.zeros((len(nodes), 3))
    for i in range(len(nodes)):
        chain = [i]
        while chain[-1] in parent:
            chain.append(parent[chain[-1]])
        p = np.zeros(3)
        for j in chain:  # from the node up: p <- T_j R_j S_j p
            n = nodes[j]
            assert "matrix" not in n
            p = Rotation.from_quat(n.get("rotation", [0, 0, 0, 1])).apply(
                p * np.asarray(n.get("scale", [1, 1, 1]))) + np.asarray(n.get("translation", [0, 0, 0]))
        out[i] = p
    return out


# --- the avatar's own proportions -------------------------------------------------

@pytest.fixture(scope="module")
def avatar():
    doc, _ = read_glb(AVATAR)
    return load_rig(AVATAR), doc, world_positions(doc)


def test_vrm0_becomes_an_loa1_rig_with_the_avatars_bone_names(avatar) -> None:
    """LOA1's 18 joints and, the avatar having all five digits of both hands,
    LOA2's 30 finger joints named by their Unity bones."""
    rig, doc, _ = avatar
    assert rig.joints == LOA2_HAND_JOINTS and rig.name == "cryptovoxels"
    assert rig.joints[:18] == LOA1_JOINTS
    human = {b["bone"]: b["node"] for b in doc["extensions"]["VRM"]["humanoid"]["humanBones"]}
    assert {"leftToes", "rightToes", "chest", "neck"} <= set(human)
    bones = dict(zip(rig.joints, rig.unity_bones, strict=True))
    assert bones["HumanoidRoot"] is None
    assert bones["l_shoulder"] == "LeftUpperArm" and bones["r_wrist"] == "RightHand"
    assert bones["l_midtarsal"] == "LeftToes" and bones["vl5"] == "Spine"
    assert sum(b is not None for b in bones.values()) == 17 + 30
    assert {j: bones[j] for j in FINGER_JOINTS} == FINGER_UNITY


def test_segment_lengths_and_widths_are_the_node_distances(avatar) -> None:
    rig, _, world = avatar
    dist = lambda a, b: float(np.linalg.norm(world[a] - world[b]))  # noqa: E731
    assert rig.upper_arm_length("left") == pytest.approx(dist(L_UPPER_ARM, L_LOWER_ARM), abs=1e-6)
    assert rig.upper_arm_length("right") == pytest.approx(dist(R_UPPER_ARM, R_LOWER_ARM), abs=1e-6)
    assert rig.forearm_length("left") == pytest.approx(dist(L_LOWER_ARM, L_HAND), abs=1e-6)
    assert rig.forearm_length("right") == pytest.approx(dist(R_LOWER_ARM, R_HAND), abs=1e-6)
    width = np.linalg.norm(rig.shoulder("left") - rig.shoulder("right"))
    assert width == pytest.approx(dist(L_UPPER_ARM, R_UPPER_ARM), abs=1e-6)
    rest = rig.rest_positions
    assert rest[rig.index("skullbase")][1] == pytest.approx(world[HEAD][1], abs=1e-6)
    assert rest[rig.index("sacroiliac")][1] == pytest.approx(world[HIPS][1], abs=1e-6)
    # Not the bundled adult's: this avatar is about 1.5 m with shorter arms.
    adult = load_rig("adult")
    assert rig.upper_arm_length("left") < adult.upper_arm_length("left") - 0.02


def test_height_is_the_meshes_extent(avatar) -> None:
    rig, doc, _ = avatar
    accessors = [doc["accessors"][p["attributes"]["POSITION"]]
                 for m in doc["meshes"] for p in m["primitives"]]
    top = max(a["max"][1] for a in accessors)
    bottom = min(a["min"][1] for a in accessors)
    assert rig.height == pytest.approx(top - bottom, abs=1e-6)
    head_top = rig.end_site_positions[rig.index("skullbase")]
    assert head_top[1] == pytest.approx(top, abs=1e-6)


def test_vrm0_avatar_faces_the_rigs_front(avatar) -> None:
    """H-Anim axes: +X the avatar's left, +Z its front, whatever glTF said."""
    rig, _, world = avatar
    assert world[L_UPPER_ARM][0] < 0 and world[L_TOES][2] < world[L_FOOT][2]  # 0.x faces -Z
    rest = rig.rest_positions
    assert rest[rig.index("l_shoulder")][0] > 0.1 > -0.1 > rest[rig.index("r_shoulder")][0]
    for side in ("l", "r"):
        assert rest[rig.index(f"{side}_midtarsal")][2] > rest[rig.index(f"{side}_ankle")][2] + 0.03
        tip = rig.end_site_positions[rig.index(f"{side}_wrist")]
        assert abs(tip[0]) > abs(rest[rig.index(f"{side}_wrist")][0]) + 0.05  # fingers outward
    pos, _ = forward_kinematics(rig, rest_pose(rig))
    assert np.allclose(pos, rest)


def humanoid_nodes(doc: dict) -> dict[str, int]:
    """Unity bone name -> node, from either version's humanBones."""
    ext = doc["extensions"]
    human = ({b["bone"]: b["node"] for b in ext["VRM"]["humanoid"]["humanBones"]}
             if "VRM" in ext else
             {b: v["node"] for b, v in ext["VRMC_vrm"]["humanoid"]["humanBones"].items()})
    return {b[0].upper() + b[1:]: n for b, n in human.items()}


def skeleton_nodes(doc: dict) -> dict[str, int]:
    """``humanoid_nodes`` and the finger bones the humanoid leaves out but the
    skeleton has: a distal bone the only child node of its intermediate, a
    thumb the one unnamed child chain of the hand (Proximal, Intermediate,
    Distal down it)."""
    nodes = humanoid_nodes(doc)
    kids = {i: n.get("children", []) for i, n in enumerate(doc["nodes"])}
    named = set(nodes.values())
    out = dict(nodes)
    for side in ("Left", "Right"):
        free = [c for c in kids[nodes[f"{side}Hand"]] if c not in named]
        chain = [f"{side}Thumb{p}" for p in ("Proximal", "Intermediate", "Distal")]
        if chain[0] not in out and len(free) == 1:
            out[chain[0]] = free[0]
        for finger in ("Thumb", "Index", "Middle", "Ring", "Little"):
            for before, bone in (("Proximal", "Intermediate"), ("Intermediate", "Distal")):
                up = out.get(f"{side}{finger}{before}")
                if f"{side}{finger}{bone}" not in out and up is not None and len(kids[up]) == 1:
                    out[f"{side}{finger}{bone}"] = kids[up][0]
    return out


def test_vmc_sends_the_avatars_own_skeleton_in_unity_axes(avatar) -> None:
    """Every Bone/Pos position is the avatar's bone offset from the nearest
    bone the stream sends above it, in Unity's axes (UniVRM 0.x wrote Unity's
    (x, y, z) as glTF (x, y, -z)); Chest, Neck and Shoulders are sent too, at rest."""
    rig, doc, world = avatar
    sent = sent_bones(rig)
    sent.pop("root")
    nodes = skeleton_nodes(doc)
    # the humanoid of this file names neither thumb nor the index distals: the
    # stream sends them from the skeleton's own nodes all the same
    unnamed = set(nodes) - set(humanoid_nodes(doc))
    assert unnamed == {f"{s}{b}" for s in ("Left", "Right") for b in
                       ("ThumbProximal", "ThumbIntermediate", "ThumbDistal", "IndexDistal")}
    extra = {"Chest", "Neck", "LeftShoulder", "RightShoulder"}   # no UpperChest in this file
    assert set(sent) == {b for b in rig.unity_bones if b} | extra
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    by_node = {nodes[b]: b for b in sent}
    to_unity = np.array([1.0, 1.0, -1.0])
    for bone, args in sent.items():
        up = parent.get(nodes[bone])
        while up is not None and up not in by_node:
            up = parent.get(up)
        base = world[up] if up is not None else np.zeros(3)
        assert np.allclose(args[:3], (world[nodes[bone]] - base) * to_unity, atol=1e-6), bone
        if bone in extra:
            assert args[3:] == (0.0, 0.0, 0.0, 1.0)
    assert np.allclose(sent["Head"][:3], (world[HEAD] - world[nodes["Neck"]]) * to_unity, atol=1e-6)
    assert np.allclose(sent["Hips"][:3], world[HIPS] * to_unity, atol=1e-6)


def test_a_bundled_rig_sends_no_extra_bones() -> None:
    sent = sent_bones(load_rig("adult"))
    assert len(sent) == 1 + 17 + 30 and "Neck" not in sent      # root, LOA1's bones, the fingers


# --- VRM 1.0 -------------------------------------------------------------------

def test_vrm1_copy_gives_the_same_rig(tmp_path: Path, avatar) -> None:
    rig0 = avatar[0]
    path = vrm1_copy(tmp_path)
    assert "VRMC_vrm" in read_glb(path)[0]["extensions"]
    rig1 = load_rig(path)
    assert rig1.name == "avatar1" and rig1.unity_bones == rig0.unity_bones
    assert np.allclose(rig1.offsets, rig0.offsets, atol=1e-6)
    for a, b in zip(rig1.end_sites, rig0.end_sites, strict=True):
        assert (a is None) == (b is None) and (a is None or np.allclose(a, b, atol=1e-6))
    glb = tmp_path / "avatar1.glb"
    glb.write_bytes(path.read_bytes())
    assert np.allclose(load_rig(str(glb)).offsets, rig0.offsets, atol=1e-6)


def test_vrm1_facing_the_wrong_way_is_one_line(tmp_path: Path) -> None:
    """A 1.0 extension on an avatar still facing -Z: its left arm points to -X."""
    path = vrm1_copy(tmp_path, turn=False)
    message = one_line_error(path)
    assert "T-pose" in message and "left upper arm" in message


# --- the receivers' conventions (docs/RECEIVERS.md) ---------------------------------

# VMC (Unity axes) -> the VRM's own glTF axes, as sign flips of (x, y, z, w) and (x, y, z).
RECEIVER_CONVERSIONS = {
    "0.x": (np.array([-1.0, -1.0, 1.0, 1.0]), np.array([1.0, 1.0, -1.0])),
    "1.0": (np.array([1.0, -1.0, -1.0, 1.0]), np.array([-1.0, 1.0, 1.0])),
}
TO_GLTF = {"0.x": np.array([-1.0, 1.0, -1.0]), "1.0": np.array([1.0, 1.0, 1.0])}


def receiver_fk(doc: dict, bones: dict, root: np.ndarray, version: str,
                positions: bool = False) -> dict[str, np.ndarray]:
    """What a three-vrm-like receiver shows, by bone: the stream's rotations,
    converted as docs/RECEIVERS.md says, set on the normalized bones (rest
    rotation identity, rest offsets the file's node positions); the bones the
    stream does not send stay at rest, and so do the bones the file's humanoid
    does not name (a receiver finds a bone by its humanoid name); the root
    moves by Root/Pos and the hips sit at Bone/Pos. With ``positions`` every
    sent bone sits at its Bone/Pos (EVMC4U's BonePositionSynchronize) instead
    of the file's rest offset. Returns the positions of the sent bones it shows."""
    q_sign, p_sign = RECEIVER_CONVERSIONS[version]
    human = humanoid_nodes(doc)
    by_node = {n: b for b, n in human.items()}
    rest = world_positions(doc)
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    world_rot: dict[int, Rotation] = {}
    pos = np.zeros_like(rest)

    def visit(i: int) -> None:
        bone = by_node.get(i)
        local = Rotation.from_quat(np.asarray(bones[bone][3:]) * q_sign) \
            if bone in bones else Rotation.identity()
        p = parent.get(i)
        if bone == "Hips":
            pos[i] = np.asarray(root) * p_sign + np.asarray(bones["Hips"][:3]) * p_sign
        elif p is None:
            pos[i] = rest[i]
        elif positions and bone in bones:   # the local position, under its parent node
            pos[i] = pos[p] + world_rot[p].apply(np.asarray(bones[bone][:3]) * p_sign)
        else:
            pos[i] = pos[p] + world_rot[p].apply(rest[i] - rest[p])
        world_rot[i] = local if p is None else world_rot[p] * local
        for c in doc["nodes"][i].get("children", []):
            visit(c)

    for i in range(len(doc["nodes"])):
        if i not in parent:
            visit(i)
    return {b: pos[human[b]] for b in bones if b in human}


def shown_and_wanted(doc: dict, rig, pose: Pose, version: str,
                     positions: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(the receiver's positions of the rig's mapped bones, the rig's FK of
    them), in the file's glTF axes. Where the avatar's Chest shares the
    spine's bend (live/body/spine.py), what it carries moves by the spread's
    shift from the rig's FK: added here, so the comparison stays exact."""
    sent = sent_bones(rig, pose)
    root = np.asarray(sent.pop("root")[:3])
    shown = receiver_fk(doc, sent, root, version, positions)
    fk = forward_kinematics(rig, pose).positions.copy()
    if getattr(rig, "vmc_spine_shares", ()) and "Chest" in sent:
        fk[carried_joints(rig)] += spread(rig, pose)[2]
    fk = fk * TO_GLTF[version]
    mapped = [b for b in rig.unity_bones if b and b in shown]
    return (np.array([shown[b] for b in mapped]),
            np.array([fk[rig.unity_bones.index(b)] for b in mapped]))


@pytest.mark.parametrize("version", ["0.x", "1.0"])
def test_documented_conversions_put_the_avatar_where_the_rig_is(tmp_path: Path, version) -> None:
    """Random poses, through the VMC encoder and the receiver conversions the
    docs give, land every sent bone of the avatar where the rig's forward
    kinematics puts it: no mirror, no turn, in either VRM version."""
    path = AVATAR if version == "0.x" else vrm1_copy(tmp_path)
    doc, _ = read_glb(path)
    rig = load_rig(path)
    rng = np.random.default_rng(7)
    for k in range(5):
        rot = Rotation.random(len(rig), random_state=k).as_quat()
        pose = Pose(rig.offsets[0] + rng.normal(scale=0.1, size=3), rot)
        for positions in (False, True):   # bone positions ignored, or applied
            shown, want = shown_and_wanted(doc, rig, pose, version, positions)
            assert len(shown) == 17 + 22      # LOA1's bones, the 22 finger bones the file names
            assert np.allclose(shown, want, atol=2e-5), (version, k, positions)


def test_without_the_avatars_extra_bones_bone_positions_misplace_it() -> None:
    """The reason Chest, Neck and Shoulders are sent: a stream of the LOA1
    bones alone (Head measured from Spine) misplaces the head of a receiver
    that applies bone positions under the avatar's Neck."""
    doc, _ = read_glb(AVATAR)
    rig = load_rig(AVATAR)
    bare = dataclasses.replace(rig, vmc_rest=(), vmc_extra_bones=())
    pose = Pose(rig.offsets[0], Rotation.random(len(rig), random_state=3).as_quat())
    head = [b for b in rig.unity_bones if b].index("Head")
    shown, want = shown_and_wanted(doc, bare, pose, "0.x", positions=True)
    assert np.linalg.norm(shown[head] - want[head]) > 0.1
    shown, want = shown_and_wanted(doc, rig, pose, "0.x", positions=True)
    assert np.allclose(shown, want, atol=2e-5)


def test_mirroring_x_is_wrong_for_a_vrm0_avatar(monkeypatch) -> None:
    """The obvious guess, VRM 1.0's X mirror on a 0.x model, misplaces its bones."""
    doc, _ = read_glb(AVATAR)
    rig = load_rig(AVATAR)
    monkeypatch.setitem(RECEIVER_CONVERSIONS, "0.x", RECEIVER_CONVERSIONS["1.0"])
    pose = Pose(rig.offsets[0], Rotation.random(len(rig), random_state=3).as_quat())
    shown, want = shown_and_wanted(doc, rig, pose, "0.x")
    assert np.abs(shown - want).max() > 0.1


# --- one line for a bad file ---------------------------------------------------

def one_line_error(path: Path | str) -> str:
    with pytest.raises(RigError) as info:
        load_rig(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert isinstance(info.value, LiveMotionError)
    return message


def _drop_bones(doc: dict, *names: str) -> None:
    human = doc["extensions"]["VRM"]["humanoid"]
    human["humanBones"] = [b for b in human["humanBones"] if b["bone"] not in names]


def test_missing_bone_vrm0(tmp_path: Path) -> None:
    message = one_line_error(edited(tmp_path, lambda d: _drop_bones(d, "leftLowerArm")))
    assert "VRM 0.x" in message and "lacks the bone leftLowerArm" in message
    message = one_line_error(edited(tmp_path, lambda d: _drop_bones(d, "head", "rightFoot")))
    assert "bones head, rightFoot" in message


def test_missing_bone_vrm1(tmp_path: Path) -> None:
    path = vrm1_copy(tmp_path)
    doc, blob = read_glb(path)
    del doc["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["spine"]
    message = one_line_error(write_glb(path, doc, blob))
    assert "VRM 1.0" in message and "lacks the bone spine" in message


def test_optional_toes_are_made_up_in_front_of_the_ankle(tmp_path: Path) -> None:
    rig = load_rig(edited(tmp_path, lambda d: _drop_bones(d, "leftToes", "rightToes")))
    bones = dict(zip(rig.joints, rig.unity_bones, strict=True))
    assert bones["l_midtarsal"] is None and bones["r_midtarsal"] is None
    rest = rig.rest_positions
    assert rest[rig.index("l_midtarsal")][2] > rest[rig.index("l_ankle")][2]
    assert "LeftToes" not in sent_bones(rig)


@pytest.mark.parametrize(("change", "words"), [
    (lambda d: d["extensions"].pop("VRM"), ["not a VRM", "VRMC_vrm"]),
    (lambda d: d["extensions"]["VRM"].pop("humanoid"), ["no humanoid.humanBones"]),
    (lambda d: d["extensions"]["VRM"]["humanoid"]["humanBones"][0].update(node=999),
     ["'hips'", "node 999"]),
])
def test_bad_vrm_documents(tmp_path: Path, change, words: list[str]) -> None:
    message = one_line_error(edited(tmp_path, change))
    for word in words:
        assert word in message, message


def test_files_that_are_not_glb(tmp_path: Path) -> None:
    text = tmp_path / "avatar.vrm"
    text.write_text("name: adult\njoints: []\n")
    assert "not a VRM" in one_line_error(text)
    cut = tmp_path / "cut.glb"
    cut.write_bytes(AVATAR.read_bytes()[:5000])
    assert "not a readable glTF binary" in one_line_error(cut)
    assert "cannot read" in one_line_error(tmp_path / "absent.vrm")


# --- end to end -----------------------------------------------------------------

def test_render_demo_with_the_avatar(tmp_path: Path, capsys) -> None:
    out = tmp_path / "demo.bvh"
    assert main(["render", "demo", "--rig", str(AVATAR), "-o", str(out), "--fps", "30"]) == 0
    assert "rig cryptovoxels" in capsys.readouterr().out
    doc = Bvh(out.read_text())
    rig = load_rig(AVATAR)
    assert set(doc.get_joints_names()) == set(rig.joints)
    for j in rig.joints[1:]:
        assert np.allclose(doc.joint_offset(j), rig.offsets[rig.index(j)], atol=1e-6), j
    assert doc.nframes > 100


def test_render_with_a_broken_avatar_is_one_line(tmp_path: Path, capsys) -> None:
    path = edited(tmp_path, lambda d: _drop_bones(d, "rightHand"))
    assert main(["render", "demo", "--rig", str(path), "-o", str(tmp_path / "x.bvh")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "rightHand" in err


def test_a_performers_entry_takes_a_vrm(tmp_path: Path) -> None:
    config = load_config(None)
    config["performers"] = [{"name": "me", "melody_channel": 1, "rhythm_channel": "clock",
                             "rig": str(AVATAR)},
                            {"name": "adult", "melody_channel": 2, "rhythm_channel": "clock"}]
    me, adult = build_performers(config, PerformerSetup(), None, 1.0, 120.0)
    assert me.rig.name == "cryptovoxels" and adult.rig.name == "adult"
    assert me.rig.arm_length("right") == pytest.approx(load_rig(AVATAR).arm_length("right"))
    broken = edited(tmp_path, lambda d: _drop_bones(d, "spine"))
    config["performers"][0]["rig"] = str(broken)
    with pytest.raises(RigError, match="lacks the bone spine") as info:
        build_performers(config, PerformerSetup(), None, 1.0, 120.0)
    assert "\n" not in str(info.value) and str(broken) in str(info.value)
