"""VRM avatars (VRM 0.x and 1.0, glTF binary ``.vrm``/``.glb``) as planning rigs.

The humanoid bone map names the nodes of the avatar's skeleton; their world
positions in the rest pose (a T-pose, which VRM requires), from the node
hierarchy's TRS or matrices, give the LOA1 rig's offsets, so reach, sweep and
clearance are the avatar's own and VMC rest positions are the avatar's bones.

Axes. The rig frame is H-Anim's (+Y up, +Z the character's front, +X its
left). A VRM 1.0 avatar faces +Z in glTF, so its positions are taken as they
are; a VRM 0.x avatar faces -Z (UniVRM 0.x exports Unity's +Z front by
negating X), so its positions are turned half a turn about Y: (-x, y, -z).

LOA1 joints and the VRM bones they stand for: sacroiliac hips, vl5 spine,
skullbase head, shoulder/elbow/wrist upperArm/lowerArm/hand, hip/knee/ankle
upperLeg/lowerLeg/foot, midtarsal toes. HumanoidRoot sits at the hips (the
rig's root is no Unity bone: live/output/vmc.py folds it into Hips). The
spine's upper bones (chest, upperChest, neck) and the shoulders (clavicles)
are spanned by one offset each (spine -> head, spine -> upper arm): the LOA1
rig has no joint for them. The VMC stream still sends them (``AvatarRig``),
so a receiver that applies bone positions gets the avatar's own skeleton:
Neck and the Shoulders at rest, Chest and UpperChest each with a share of
the spine's bend where they carry the head and both arms (live/body/spine.py).

The body volume (the capsules the arms are kept out of) is measured on the
avatar's skinned mesh (live/body/volume.py).

Fingers. When the avatar has all five digits of both hands, three bones
each, the rig gets LOA2's 30 finger joints (live/body/rig.py FINGER_JOINTS)
at the avatar's own bone positions. A VRM humanoid may leave finger bones
out of its map (a thumb, a distal bone) while its skeleton has them: a
missing distal is the only child node of its intermediate, a missing thumb
the one child chain of the hand that no mapped finger starts (``finger_nodes``).
Each fingertip is the distal bone's child node if it has one, else the distal
bone's length again past it, 0.8 of the bone before. VRM 1.0's thumb bones are
Metacarpal, Proximal, Distal; VRM 0.x's (Unity's) Proximal, Intermediate, Distal.

End sites (leaves' tips, drawn and written to BVH) come from the avatar too:
the head's from the top of its meshes, the hand's from the middle finger, the
toe's from the sole (the meshes' lowest point).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from pygltflib import GLTF2
from scipy.spatial.transform import Rotation

from live.body.rig import (
    DIGITS,
    FINGER_JOINTS,
    FINGER_PARENT,
    FINGER_UNITY,
    HUMAN_BODY_BONES,
    LOA1_JOINTS,
    LOA1_PARENT_INDEX,
    LOA2_HAND_JOINTS,
    LOA2_HAND_PARENT,
    Rig,
)
from live.errors import RigError

log = logging.getLogger(__name__)
GLB_MAGIC = b"glTF"
# LOA1 joint -> the VRM humanoid bone it stands for (VRM names are Unity's
# HumanBodyBones with a lower-case first letter, in both versions).
LOA1_VRM_BONES: dict[str, str] = {
    "sacroiliac": "hips", "vl5": "spine", "skullbase": "head",
    "l_hip": "leftUpperLeg", "l_knee": "leftLowerLeg", "l_ankle": "leftFoot",
    "l_midtarsal": "leftToes",
    "r_hip": "rightUpperLeg", "r_knee": "rightLowerLeg", "r_ankle": "rightFoot",
    "r_midtarsal": "rightToes",
    "l_shoulder": "leftUpperArm", "l_elbow": "leftLowerArm", "l_wrist": "leftHand",
    "r_shoulder": "rightUpperArm", "r_elbow": "rightLowerArm", "r_wrist": "rightHand",
}
OPTIONAL_BONES = frozenset({"leftToes", "rightToes"})
REQUIRED_BONES: tuple[str, ...] = tuple(
    b for b in LOA1_VRM_BONES.values() if b not in OPTIONAL_BONES)
# From glTF to the H-Anim frame, by the way each version's avatar faces.
TO_HANIM = {"0.x": np.array([-1.0, 1.0, -1.0]), "1.0": np.array([1.0, 1.0, 1.0])}
_MIN_BONE = 0.01           # metres; the arm IK divides by arm bone lengths
# Proportions for tips a file does not give (the bundled adult rig's ratios):
_HAND_PER_FOREARM = 0.68   # wrist to fingertip, per forearm length
_HEAD_PER_HIPS = 0.15      # head joint to head top, per hips height above the sole
_TOE_TIP_PER_TOE = 0.5     # toe joint to toe tip, per foot-to-toe horizontal length


# The avatar's bones between Spine and the Head or an UpperArm that LOA1 has no
# joint for; the VMC stream sends them at rest, in parent-first order.
BETWEEN_BONES: tuple[str, ...] = ("chest", "upperChest", "neck", "leftShoulder", "rightShoulder")


def _unity(bone: str) -> str:
    return bone[0].upper() + bone[1:]


@dataclass(frozen=True, eq=False)
class AvatarRig(Rig):
    """The LOA1 rig of a VRM avatar, with what the VMC stream needs to send
    the avatar's own skeleton (live/output/vmc.py reads both fields):

    ``vmc_extra_bones``: (Unity bone, rest offset from its humanoid parent) of
    the bones in ``BETWEEN_BONES`` the avatar has, sent with the identity
    rotation except for those in ``vmc_spine_shares``.
    ``vmc_spine_shares``: the extra spine bones (Chest, UpperChest, bottom up)
    that carry the head and both arms; they and Spine each take an equal
    share of the rig's Spine rotation (live/body/spine.py), which turns the
    head and arms exactly as the rig does and moves them by a millimetre or
    two for a conductor's sway.
    ``vmc_rest``: (Unity bone, rest offset from its humanoid parent) of each
    mapped bone, which differs from the LOA1 offset for Head and the UpperArms
    when extra bones sit between them and Spine. Offsets in H-Anim axes."""

    vmc_extra_bones: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    vmc_rest: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    vmc_spine_shares: tuple[str, ...] = ()


def load_vrm_rig(path: str | Path) -> AvatarRig:
    """The planning rig of the VRM avatar in ``path``, its body volume derived
    from its proportions (``live.body.rigs.load_rig`` measures it on the mesh).

    Raises RigError with one line naming the file and what is wrong or missing."""
    path = Path(path)
    gltf = read_glb(path)
    version, bones = humanoid_bones(gltf, path)
    missing = [b for b in REQUIRED_BONES if b not in bones]
    if missing:
        raise RigError(f"{path}: the VRM {version} humanoid lacks the bone"
                       f"{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
    parent = node_parents(gltf, path)
    matrices = world_matrices(gltf, parent)
    if np.isnan(matrices).any():
        raise RigError(f"{path}: the node hierarchy has a cycle")
    world = matrices[:, :3, 3] * TO_HANIM[version]
    floor, top = _mesh_bounds_y(gltf, matrices)
    fingers = finger_nodes(bones, parent, version)
    rig = _build(path, {b: world[n] for b, n in bones.items()}, floor, top,
                 {j: world[n] for j, n in fingers.items()})
    extra, rest = _stream_skeleton(bones, parent, world)
    shares = tuple(_unity(b) for b in shared_spine_bones(bones, parent))
    return AvatarRig(**{f.name: getattr(rig, f.name) for f in fields(Rig)},
                     vmc_extra_bones=extra, vmc_rest=rest, vmc_spine_shares=shares)


def read_glb(path: Path) -> Any:
    try:
        with open(path, "rb") as fh:
            magic = fh.read(4)
    except OSError as err:
        raise RigError(f"{path}: cannot read: {err.strerror or err}") from None
    if magic != GLB_MAGIC:
        raise RigError(f"{path}: not a VRM: a VRM is a binary glTF, which starts with 'glTF'")
    try:
        return GLTF2().load_binary(str(path))
    except Exception as err:  # pygltflib raises what its parsers raise
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise RigError(f"{path}: not a readable glTF binary: {first}") from None


def humanoid_bones(gltf: Any, path: Path) -> tuple[str, dict[str, int]]:
    """The VRM version ('0.x' or '1.0') and its humanoid bone -> node index map."""
    ext = gltf.extensions or {}
    count = len(gltf.nodes)
    if isinstance(ext.get("VRMC_vrm"), dict):
        version, human = "1.0", ext["VRMC_vrm"].get("humanoid")
        raw = human.get("humanBones") if isinstance(human, dict) else None
        pairs = list(raw.items()) if isinstance(raw, dict) else None
        pairs = None if pairs is None else [
            (b, v.get("node") if isinstance(v, dict) else None) for b, v in pairs]
    elif isinstance(ext.get("VRM"), dict):
        version, human = "0.x", ext["VRM"].get("humanoid")
        raw = human.get("humanBones") if isinstance(human, dict) else None
        pairs = None if not isinstance(raw, list) else [
            (v.get("bone"), v.get("node")) if isinstance(v, dict) else (None, None)
            for v in raw]
    else:
        raise RigError(f"{path}: not a VRM: the glTF has neither a VRMC_vrm (VRM 1.0) "
                       f"nor a VRM (VRM 0.x) extension")
    if pairs is None:
        raise RigError(f"{path}: the VRM {version} extension has no humanoid.humanBones")
    bones: dict[str, int] = {}
    for bone, node in pairs:
        if not isinstance(bone, str) or isinstance(node, bool) or not isinstance(node, int) \
                or not 0 <= node < count:
            raise RigError(f"{path}: VRM {version} humanoid bone {bone!r} names node {node!r}, "
                           f"not one of the file's {count} nodes")
        bones[bone] = node
    return version, bones


def _local_matrix(node: Any) -> np.ndarray:
    if node.matrix is not None:
        return np.asarray(node.matrix, dtype=float).reshape(4, 4).T  # glTF is column-major
    m = np.eye(4)
    scale = np.asarray(node.scale if node.scale is not None else (1.0, 1.0, 1.0), dtype=float)
    rotation = node.rotation if node.rotation is not None else (0.0, 0.0, 0.0, 1.0)
    m[:3, :3] = Rotation.from_quat(rotation).as_matrix() * scale
    if node.translation is not None:
        m[:3, 3] = node.translation
    return m


def node_parents(gltf: Any, path: Path) -> list[int]:
    """Every node's parent index, -1 for a root."""
    count = len(gltf.nodes)
    parent = [-1] * count
    for i, node in enumerate(gltf.nodes):
        for c in node.children or ():
            if not 0 <= c < count or parent[c] >= 0 or c == i:
                raise RigError(f"{path}: node {i} has a bad child {c} (not a tree)")
            parent[c] = i
    return parent


def world_matrices(gltf: Any, parent: list[int]) -> np.ndarray:
    """Every node's world matrix (n, 4, 4) in the rest pose, down from the roots."""
    count = len(gltf.nodes)
    world = np.full((count, 4, 4), np.nan)
    stack = [i for i in range(count) if parent[i] < 0]
    while stack:
        i = stack.pop()
        local = _local_matrix(gltf.nodes[i])
        world[i] = local if parent[i] < 0 else world[parent[i]] @ local
        stack.extend(gltf.nodes[i].children or ())
    return world


def _mesh_bounds_y(gltf: Any, world: np.ndarray) -> tuple[float | None, float | None]:
    """Lowest and highest point of the meshes (from POSITION accessors' bounds),
    None when the file gives none. Skinned meshes are in the skeleton's bind
    space, which is the scene's in a VRM; y does not depend on the facing."""
    lo: list[float] = []
    hi: list[float] = []
    for node_index, node in enumerate(gltf.nodes):
        if node.mesh is None or not 0 <= node.mesh < len(gltf.meshes):
            continue
        for prim in gltf.meshes[node.mesh].primitives:
            acc_index = getattr(prim.attributes, "POSITION", None)
            if acc_index is None or not 0 <= acc_index < len(gltf.accessors):
                continue
            acc = gltf.accessors[acc_index]
            if not acc.min or not acc.max or len(acc.min) != 3 or len(acc.max) != 3:
                continue
            corners = np.array([[x, y, z, 1.0] for x in (acc.min[0], acc.max[0])
                                for y in (acc.min[1], acc.max[1])
                                for z in (acc.min[2], acc.max[2])])
            if node.skin is None:
                corners = corners @ world[node_index].T
            lo.append(float(corners[:, 1].min()))
            hi.append(float(corners[:, 1].max()))
    return (min(lo), max(hi)) if lo else (None, None)


_VRM_DIGIT = {"thumb": "Thumb", "index": "Index", "middle": "Middle", "ring": "Ring",
              "pinky": "Little"}
_PHALANGES = {"0.x": ("Proximal", "Intermediate", "Distal"),
              "1.0": ("Proximal", "Intermediate", "Distal")}
_THUMB_1_0 = ("Metacarpal", "Proximal", "Distal")
_TIP_SHARE = 0.8    # a fingertip past the distal joint, per the bone before it


def _only_child(node: int, parent: list[int]) -> int | None:
    kids = [i for i, p in enumerate(parent) if p == node]
    return kids[0] if len(kids) == 1 else None


def finger_nodes(bones: dict[str, int], parent: list[int], version: str) -> dict[str, int]:
    """The node of each LOA2 finger joint (and ``<joint>.tip`` for a tip
    node, when the skeleton has one) if the avatar has all 30, else {}."""
    out: dict[str, int] = {}
    for s, side in (("l", "left"), ("r", "right")):
        hand = bones.get(f"{side}Hand")
        if hand is None:
            return {}
        for digit in DIGITS:
            names = _THUMB_1_0 if digit == "thumb" and version == "1.0" else _PHALANGES[version]
            chain = [bones.get(f"{side}{_VRM_DIGIT[digit]}{n}") for n in names]
            if chain[0] is None and digit == "thumb":
                chain[0] = _free_chain(hand, bones, parent)
            for k in (1, 2):
                before = chain[k - 1]
                if chain[k] is None and before is not None:
                    chain[k] = _only_child(before, parent)
            nodes = [n for n in chain if n is not None]
            if len(nodes) != len(chain):
                return {}
            for k, node in enumerate(nodes):
                out[f"{s}_{digit}{k + 1}"] = node
            tip = _only_child(nodes[2], parent)
            if tip is not None:
                out[f"{s}_{digit}3.tip"] = tip
    return out


def _free_chain(hand: int, bones: dict[str, int], parent: list[int]) -> int | None:
    """The one child of ``hand`` no humanoid bone names (the thumb a map left out)."""
    named = set(bones.values())
    kids = [i for i, p in enumerate(parent) if p == hand and i not in named]
    return kids[0] if len(kids) == 1 else None


_Offsets = tuple[tuple[str, tuple[float, float, float]], ...]
SPINE_UPPER = ("chest", "upperChest")   # bones that may share the spine's bend


def _path_up(node: int, parent: list[int]) -> list[int]:
    chain = []
    while node >= 0:
        chain.append(node)
        node = parent[node]
    return chain


def shared_spine_bones(bones: dict[str, int], parent: list[int]) -> tuple[str, ...]:
    """The VRM bones above spine that carry the head and both upper arms
    (so a share of the bend there turns all three alike), bottom up."""
    if "spine" not in bones:
        return ()
    spine = bones["spine"]
    common: set[int] | None = None
    for top in ("head", "leftUpperArm", "rightUpperArm"):
        chain = _path_up(bones[top], parent) if top in bones else []
        inner = set(chain[1:chain.index(spine)]) if spine in chain else set()
        common = inner if common is None else common & inner
    return tuple(b for b in SPINE_UPPER if b in bones and bones[b] in (common or set()))


def _stream_skeleton(bones: dict[str, int], parent: list[int],
                     world: np.ndarray) -> tuple[_Offsets, _Offsets]:
    """(extra bones, rest offsets of the mapped ones), each as (Unity bone,
    offset from the nearest ancestor the stream sends), for AvatarRig."""
    def path_up(node: int) -> list[int]:
        return _path_up(node, parent)

    spine = bones["spine"]
    inner: set[int] = set()
    for top in ("head", "leftUpperArm", "rightUpperArm"):
        chain = path_up(bones[top])
        if spine in chain:
            inner.update(chain[1:chain.index(spine)])
    extra = [b for b in BETWEEN_BONES if b in bones and bones[b] in inner]
    sent = {bones[b]: b for b in (*LOA1_VRM_BONES.values(), *extra) if b in bones}

    def offset(bone: str) -> tuple[float, float, float]:
        node = bones[bone]
        up = next((n for n in path_up(node)[1:] if n in sent), None)
        x, y, z = world[node] - (world[up] if up is not None else 0.0)
        return (float(x), float(y), float(z))

    mapped = [b for b in LOA1_VRM_BONES.values() if b in bones and b != "hips"]
    return (tuple((_unity(b), offset(b)) for b in extra),
            tuple((_unity(b), offset(b)) for b in mapped))


def _build(path: Path, at: dict[str, np.ndarray], floor: float | None,
           top: float | None, fingers: dict[str, np.ndarray] | None = None) -> Rig:
    """Offsets from parent joints, unity names and end sites, from bone positions."""
    pos = {j: at[b] for j, b in LOA1_VRM_BONES.items() if b in at}
    hips = pos["sacroiliac"]
    sole = floor if floor is not None else 0.0
    for side, sign in (("l", 1.0), ("r", -1.0)):
        if (pos[f"{side}_elbow"][0] - pos[f"{side}_shoulder"][0]) * sign <= 0.0:
            raise RigError(f"{path}: the rest pose is not a T-pose facing the VRM's front: the "
                           f"{'left' if side == 'l' else 'right'} upper arm does not point to "
                           f"the avatar's {'left' if side == 'l' else 'right'}")
        if f"{side}_midtarsal" not in pos:  # no toes bone: a toe joint in front of the ankle
            ankle_height = max(pos[f"{side}_ankle"][1] - sole, _MIN_BONE)
            pos[f"{side}_midtarsal"] = pos[f"{side}_ankle"] + [0.0, -0.6 * ankle_height,
                                                               1.2 * ankle_height]
    pos["HumanoidRoot"] = hips
    offsets = np.array([pos[j] - (pos[LOA1_JOINTS[p]] if p >= 0 else 0.0)
                        for j, p in zip(LOA1_JOINTS, LOA1_PARENT_INDEX, strict=True)])
    for j in ("l_elbow", "l_wrist", "r_elbow", "r_wrist", "skullbase"):
        length = float(np.linalg.norm(offsets[LOA1_JOINTS.index(j)]))
        if length < _MIN_BONE:
            raise RigError(f"{path}: the VRM bone {LOA1_VRM_BONES[j]} is {length * 100:.1f} cm "
                           f"from its parent, under 1 cm")
    unity = []
    for j in LOA1_JOINTS:
        bone = LOA1_VRM_BONES.get(j)
        name = None if bone is None or bone not in at else _unity(bone)
        if name is not None and name not in HUMAN_BODY_BONES:
            raise RigError(f"{path}: VRM bone {bone} has no Unity HumanBodyBones name")
        unity.append(name)
    ends = {
        "skullbase": _head_tip(pos, top),
        "l_wrist": _hand_tip(pos, at, "l", "left"),
        "r_wrist": _hand_tip(pos, at, "r", "right"),
        "l_midtarsal": _toe_tip(pos, "l", sole),
        "r_midtarsal": _toe_tip(pos, "r", sole),
    }
    joints: tuple[str, ...] = LOA1_JOINTS
    parents: tuple[int, ...] = LOA1_PARENT_INDEX
    if fingers:
        joints = LOA2_HAND_JOINTS
        parents = tuple(-1 if LOA2_HAND_PARENT[j] is None else joints.index(LOA2_HAND_PARENT[j])
                        for j in joints)
        for j in FINGER_JOINTS:
            pos[j] = fingers[j]
        offsets = np.vstack([offsets, [pos[j] - pos[FINGER_PARENT[j]]
                                       for j in FINGER_JOINTS]])
        for k, j in enumerate(FINGER_JOINTS):
            if np.linalg.norm(offsets[len(LOA1_JOINTS) + k]) < 1e-4:
                raise RigError(f"{path}: the VRM finger bone {FINGER_UNITY[j]} sits on its parent")
        unity += [FINGER_UNITY[j] for j in FINGER_JOINTS]
        for j in FINGER_JOINTS:
            if not j.endswith("3"):
                continue
            tip = fingers.get(f"{j}.tip")
            before = pos[j] - pos[FINGER_PARENT[j]]
            reach = (tip - pos[j]) if tip is not None else _TIP_SHARE * before
            if np.linalg.norm(reach) < 1e-4:
                reach = _TIP_SHARE * before
            ends[j] = reach
    return Rig(name=path.stem, joints=joints, parents=parents,
               offsets=offsets, unity_bones=tuple(unity),
               end_sites=tuple(None if j not in ends else _point(ends[j]) for j in joints),
               source=str(path))


def _point(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _head_tip(pos: dict[str, np.ndarray], top: float | None) -> np.ndarray:
    head = pos["skullbase"]
    fallback = _HEAD_PER_HIPS * (pos["sacroiliac"][1] - min(pos["l_midtarsal"][1],
                                                            pos["r_midtarsal"][1]))
    rise = top - head[1] if top is not None and top - head[1] > _MIN_BONE else fallback
    return np.array([0.0, max(rise, _MIN_BONE), 0.0])


def _hand_tip(pos: dict[str, np.ndarray], at: dict[str, np.ndarray], s: str,
              side: str) -> np.ndarray:
    """The middle fingertip, one distal bone past the distal joint; else a hand
    of the usual proportion along the forearm."""
    distal, middle = at.get(f"{side}MiddleDistal"), at.get(f"{side}MiddleIntermediate")
    wrist = pos[f"{s}_wrist"]
    if distal is not None and middle is not None:
        reach = np.asarray(distal + (distal - middle) - wrist, dtype=float)
        if np.linalg.norm(reach) > _MIN_BONE:
            return reach
    return np.asarray(_HAND_PER_FOREARM * (wrist - pos[f"{s}_elbow"]), dtype=float)


def _toe_tip(pos: dict[str, np.ndarray], s: str, sole: float) -> np.ndarray:
    toe, ankle = pos[f"{s}_midtarsal"], pos[f"{s}_ankle"]
    ahead = math.hypot(*(toe - ankle)[[0, 2]])
    return np.array([0.0, min(sole - toe[1], 0.0), max(_TOE_TIP_PER_TOE * ahead, _MIN_BONE)])
