"""Skeletons and poses (docs/DESIGN.md §5.1): H-Anim LOA1 rigs read from YAML, and
forward kinematics.

A rig is data (``rigs/*.yaml``, or a user's file): 18 LOA1 joints, each with
its parent, its offset from the parent in metres in the rest pose (a T-pose),
its Unity HumanBodyBones name and, for leaves, an end site; optionally
followed by LOA2's 30 finger joints (``FINGER_JOINTS``), whose wrists keep
their end site (the hand's tip, for the body volume). Frame: +Y up,
+Z front, +X the character's left.

A ``Pose`` holds local joint rotations relative to the T-pose, in the parent's
frame, as quaternions (x, y, z, w); leading dimensions may be frames. Forward
kinematics follows BVH: ``world_rot[j] = world_rot[parent] * local[j]`` and
``world_pos[j] = world_pos[parent] + world_rot[parent] @ offset[j]``; the
root sits at ``pose.root_position``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from live.body.rotations import mul, rotate
from live.config.loader import load_yaml
from live.errors import RigError
from live.jit import kernel

LOA1_JOINTS: tuple[str, ...] = (
    "HumanoidRoot", "sacroiliac",
    "l_hip", "l_knee", "l_ankle", "l_midtarsal",
    "r_hip", "r_knee", "r_ankle", "r_midtarsal",
    "vl5", "skullbase",
    "l_shoulder", "l_elbow", "l_wrist",
    "r_shoulder", "r_elbow", "r_wrist",
)
LOA1_PARENT: dict[str, str | None] = {
    "HumanoidRoot": None, "sacroiliac": "HumanoidRoot",
    "l_hip": "sacroiliac", "l_knee": "l_hip", "l_ankle": "l_knee", "l_midtarsal": "l_ankle",
    "r_hip": "sacroiliac", "r_knee": "r_hip", "r_ankle": "r_knee", "r_midtarsal": "r_ankle",
    "vl5": "sacroiliac", "skullbase": "vl5",
    "l_shoulder": "vl5", "l_elbow": "l_shoulder", "l_wrist": "l_elbow",
    "r_shoulder": "vl5", "r_elbow": "r_shoulder", "r_wrist": "r_elbow",
}
LOA1_PARENT_INDEX: tuple[int, ...] = tuple(
    -1 if LOA1_PARENT[j] is None else LOA1_JOINTS.index(LOA1_PARENT[j]) for j in LOA1_JOINTS)
LOA1_LEAVES = frozenset(j for j in LOA1_JOINTS if j not in LOA1_PARENT.values())

# H-Anim LOA2's finger joints (H-Anim 1.1 names), three per digit: the thumb's
# carpometacarpal, metacarpophalangeal and interphalangeal joints (l_thumb1..3),
# each finger's knuckle and its two interphalangeal joints (l_index1..3 ...
# l_pinky1..3). LOA2's metacarpals (l_index0 ...) are left out: they do not
# move visibly and Unity's humanoid has no bone for them, so each finger's
# first joint hangs from the wrist. Appended after the 18 LOA1 joints, left
# hand then right, so the LOA1 order (each elbow and wrist right after its
# shoulder) stays as the IK needs it.
DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")
_UNITY_DIGIT = {"thumb": "Thumb", "index": "Index", "middle": "Middle", "ring": "Ring",
                "pinky": "Little"}
_UNITY_PHALANX = ("Proximal", "Intermediate", "Distal")
FINGER_JOINTS: tuple[str, ...] = tuple(
    f"{s}_{d}{k}" for s in ("l", "r") for d in DIGITS for k in (1, 2, 3))
FINGER_PARENT: dict[str, str] = {
    f"{s}_{d}{k}": (f"{s}_wrist" if k == 1 else f"{s}_{d}{k - 1}")
    for s in ("l", "r") for d in DIGITS for k in (1, 2, 3)}
FINGER_UNITY: dict[str, str] = {
    f"{s}_{d}{k}": f"{side}{_UNITY_DIGIT[d]}{_UNITY_PHALANX[k - 1]}"
    for s, side in (("l", "Left"), ("r", "Right")) for d in DIGITS for k in (1, 2, 3)}
LOA2_HAND_JOINTS: tuple[str, ...] = LOA1_JOINTS + FINGER_JOINTS
LOA2_HAND_PARENT: dict[str, str | None] = {**LOA1_PARENT, **FINGER_PARENT}
FINGER_TIPS = frozenset(j for j in FINGER_JOINTS if j.endswith("3"))

_FINGERS = [f"{s}{f}{p}" for s in ("Left", "Right")
            for f in ("Thumb", "Index", "Middle", "Ring", "Little")
            for p in ("Proximal", "Intermediate", "Distal")]
# Unity's HumanBodyBones enum (without LastBone): the names a VMC receiver knows.
HUMAN_BODY_BONES = frozenset([
    "Hips", "Spine", "Chest", "UpperChest", "Neck", "Head", "Jaw", "LeftEye", "RightEye",
    *(f"{s}{b}" for s in ("Left", "Right")
      for b in ("UpperLeg", "LowerLeg", "Foot", "Toes", "Shoulder", "UpperArm", "LowerArm", "Hand")),
    *_FINGERS,
])

_SIDES = {"l": "l", "left": "l", "r": "r", "right": "r"}
_TOP_KEYS = frozenset({"name", "description", "limits", "joints", "body"})
_JOINT_KEYS = frozenset({"name", "parent", "offset", "unity", "end_site"})
_LIMIT_KEYS = frozenset({"elbow_flexion_deg", "wrist_bend_deg"})
_DEFAULT_WRIST_DEG = 40.0   # how far a hand bends off the forearm's line, any direction
_DEFAULT_ELBOW_DEG = (0.0, 150.0)
_MIN_ARM_BONE = 0.01  # metres; the arm IK divides by these lengths
# Body volume defaults as shares of the rig's own lengths (an adult's proportions):
# torso radius / half the shoulder width, head radius / skullbase-to-head-top,
# limb radii / their bone's length (the hand's: its end site).
_VOLUME_SHARES = {"torso_radius": 0.7, "head_radius": 0.75, "upper_arm_radius": 0.155,
                  "forearm_radius": 0.15, "hand_radius": 0.18}


@dataclass(frozen=True, slots=True)
class BodyVolume:
    """Capsule radii (m) the motion keeps the arms out of: the torso (pelvis to
    the point between the shoulders), the head (skullbase to the head's centre)
    and each arm's upper arm, forearm and hand. See live/body/contact.py."""

    torso_radius: float
    head_radius: float
    upper_arm_radius: float
    forearm_radius: float
    hand_radius: float


def _side(side: str) -> str:
    try:
        return _SIDES[side]
    except KeyError:
        raise ValueError(f"side must be 'left' or 'right', not {side!r}") from None


@dataclass(frozen=True, eq=False)
class Rig:
    """An LOA1 skeleton in its T-pose rest. Joints are in ``LOA1_JOINTS`` order
    (parents before children, ``joints[0] == "HumanoidRoot"``); ``offsets[0]``
    is the root's rest position; ``end_sites[j]`` is a leaf's tip offset (None
    for inner joints); ``elbow_flexion`` is the allowed range in radians.
    Arrays stay writeable because scipy's ``Rotation.apply`` refuses read-only
    input: do not modify them (the accessors below return copies)."""

    name: str
    joints: tuple[str, ...]
    parents: tuple[int, ...]          # -1 for the root
    offsets: np.ndarray               # (n, 3); treat as read-only
    unity_bones: tuple[str | None, ...]
    end_sites: tuple[tuple[float, float, float] | None, ...]
    elbow_flexion: tuple[float, float] = (math.radians(0.0), math.radians(150.0))
    source: str = ""
    volume_radii: dict[str, float] | None = None   # the YAML's body: values; the rest derived
    wrist_bend: float = math.radians(_DEFAULT_WRIST_DEG)   # radians, limits.wrist_bend_deg

    def __len__(self) -> int:
        return len(self.joints)

    @property
    def has_fingers(self) -> bool:
        """The rig carries LOA2's finger joints (after the 18 LOA1 ones)."""
        return len(self.joints) > len(LOA1_JOINTS)

    @cached_property
    def _index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.joints)}

    def index(self, joint: str) -> int:
        """The position of ``joint`` in ``joints``; KeyError for an unknown name."""
        try:
            return self._index[joint]
        except KeyError:
            raise KeyError(f"rig {self.name} has no joint {joint!r}") from None

    def children(self, joint: int) -> tuple[int, ...]:
        return tuple(i for i, p in enumerate(self.parents) if p == joint)

    @cached_property
    def parent_array(self) -> np.ndarray:
        """``parents`` as an index array (-1 for the root), read-only."""
        out = np.array(self.parents, dtype=np.intp)
        out.setflags(write=False)
        return out

    @cached_property
    def rest_positions(self) -> np.ndarray:
        """World positions (n, 3) of the joints in the T-pose (pure offset sums)."""
        pos = np.zeros((len(self.joints), 3))
        for i, p in enumerate(self.parents):
            pos[i] = self.offsets[i] + (pos[p] if p >= 0 else 0.0)
        return pos

    @cached_property
    def end_site_positions(self) -> dict[int, np.ndarray]:
        """Rest world position of each leaf's end site, keyed by joint index."""
        return {i: self.rest_positions[i] + np.asarray(e)
                for i, e in enumerate(self.end_sites) if e is not None}

    @property
    def height(self) -> float:
        """Top of the head minus the lowest point, in the rest pose."""
        pts = np.vstack([self.rest_positions, *self.end_site_positions.values()])
        return float(pts[:, 1].max() - pts[:, 1].min())

    def joint(self, side: str, part: str) -> int:
        """Index of ``part`` ('shoulder', 'elbow', 'wrist', 'hip', ...) on ``side``."""
        return self.index(f"{_side(side)}_{part}")

    def shoulder(self, side: str) -> np.ndarray:
        """Rest position of the shoulder joint on ``side`` ('left'/'right')."""
        return self.rest_positions[self.joint(side, "shoulder")].copy()

    def wrist(self, side: str) -> np.ndarray:
        return self.rest_positions[self.joint(side, "wrist")].copy()

    def upper_arm_length(self, side: str) -> float:
        return float(np.linalg.norm(self.offsets[self.joint(side, "elbow")]))

    def forearm_length(self, side: str) -> float:
        return float(np.linalg.norm(self.offsets[self.joint(side, "wrist")]))

    def arm_length(self, side: str) -> float:
        """Shoulder to wrist with the elbow straight: the arm's reach."""
        return self.upper_arm_length(side) + self.forearm_length(side)

    @cached_property
    def volume(self) -> BodyVolume:
        """The body volume: the rig's ``body:`` radii, each missing one derived
        from the rig's lengths (so it scales with the rig)."""
        given = self.volume_radii or {}
        head = self.end_sites[self.index("skullbase")] or (0.0, 0.0, 0.0)
        hand = self.end_sites[self.index("r_wrist")] or (0.0, 0.0, 0.0)
        base = {"torso_radius": 0.5 * float(abs(self.shoulder("left")[0] - self.shoulder("right")[0])),
                "head_radius": float(np.linalg.norm(head)),
                "upper_arm_radius": self.upper_arm_length("right"),
                "forearm_radius": self.forearm_length("right"),
                "hand_radius": float(np.linalg.norm(hand))}
        return BodyVolume(**{k: float(given.get(k, _VOLUME_SHARES[k] * base[k]))
                             for k in _VOLUME_SHARES})


# --- poses and forward kinematics --------------------------------------------

@dataclass(frozen=True, slots=True)
class Pose:
    """Root position (..., 3) and local joint rotations (..., n, 4), (x, y, z, w),
    T-pose relative, in the parent's frame. Leading dims (frames) must agree."""

    root_position: np.ndarray
    rotations: np.ndarray

    def __post_init__(self) -> None:
        root = np.asarray(self.root_position, dtype=float)
        rot = np.asarray(self.rotations, dtype=float)
        if root.shape[-1:] != (3,) or rot.ndim < 2 or rot.shape[-1] != 4 \
                or rot.shape[:-2] != root.shape[:-1]:
            raise ValueError(f"Pose wants root (...,3) and rotations (...,n,4) with the same "
                             f"leading dims, got {root.shape} and {rot.shape}")
        object.__setattr__(self, "root_position", root)
        object.__setattr__(self, "rotations", rot)

    @property
    def shape(self) -> tuple[int, ...]:
        """The leading (frame) dims: () for one pose, (frames,) for a clip."""
        return self.root_position.shape[:-1]

    def __len__(self) -> int:
        if not self.shape:
            raise TypeError("a single Pose has no length")
        return self.shape[0]

    def frame(self, i: int) -> Pose:
        return Pose(self.root_position[i], self.rotations[i])


def rest_pose(rig: Rig, shape: tuple[int, ...] = ()) -> Pose:
    """The T-pose (all identity rotations, root at rest) with leading dims ``shape``."""
    rot = np.zeros(shape + (len(rig), 4))
    rot[..., 3] = 1.0
    return Pose(np.broadcast_to(rig.offsets[0], shape + (3,)).copy(), rot)


def stack_poses(poses: list[Pose] | tuple[Pose, ...]) -> Pose:
    """Single poses -> one Pose with a leading frame dim (for a BVH of live frames)."""
    return Pose(np.stack([p.root_position for p in poses]),
                np.stack([p.rotations for p in poses]))


class FK(NamedTuple):
    """Forward kinematics in the character frame; unpacks as (positions, rotations)."""

    positions: np.ndarray        # (..., n, 3) world joint positions
    rotations: np.ndarray        # (..., n, 4) world joint rotations


def forward_kinematics(rig: Rig, pose: Pose) -> FK:
    """World joint positions (..., n, 3) and rotations (..., n, 4) of ``pose``:
    one compiled loop over frames and joints (``_fk``), the same for the live
    frame and a whole render."""
    lead = pose.shape
    n = len(rig)
    pos = np.empty(lead + (n, 3))
    world = np.empty(lead + (n, 4))
    _fk(rig.parent_array, rig.offsets, np.ascontiguousarray(pose.root_position).reshape(-1, 3),
        np.ascontiguousarray(pose.rotations).reshape(-1, n, 4), pos.reshape(-1, n, 3),
        world.reshape(-1, n, 4))
    return FK(pos, world)


@kernel
def _fk(parents: np.ndarray, offsets: np.ndarray, root: np.ndarray, local: np.ndarray,
        pos: np.ndarray, world: np.ndarray) -> None:
    """world[j] = world[parent] * local[j], pos[j] = pos[parent] + world[parent]
    offset[j], joint by joint in the rig's order (parents before children)."""
    for f in range(local.shape[0]):
        # component by component: an array assigned to a slice compiles
        # numba's broadcasting setitem, seconds on the first run (docs/DESIGN.md §7)
        world[f, 0, 0], world[f, 0, 1], world[f, 0, 2], world[f, 0, 3] = \
            local[f, 0, 0], local[f, 0, 1], local[f, 0, 2], local[f, 0, 3]
        pos[f, 0, 0], pos[f, 0, 1], pos[f, 0, 2] = root[f, 0], root[f, 1], root[f, 2]
        for j in range(1, local.shape[1]):
            p = parents[j]
            parent = world[f, p]
            world[f, j, 0], world[f, j, 1], world[f, j, 2], world[f, j, 3] = mul(parent, local[f, j])
            x, y, z = rotate(parent, offsets[j])
            pos[f, j, 0] = pos[f, p, 0] + x
            pos[f, j, 1] = pos[f, p, 1] + y
            pos[f, j, 2] = pos[f, p, 2] + z


def joint_positions(rig: Rig, pose: Pose) -> np.ndarray:
    """World joint positions (..., n, 3) of ``pose``."""
    return forward_kinematics(rig, pose).positions


# --- loading -----------------------------------------------------------------

def rigs_dir() -> Path:
    """Bundled rigs: ``live/rigs`` inside a wheel, ``<repo>/rigs`` in a checkout."""
    package = Path(__file__).resolve().parent.parent
    inside = package / "rigs"
    return inside if inside.is_dir() else package.parent / "rigs"


DEFAULT_RIG = "adult"   # rigs/adult.yaml: the rig used unless one is named
AVATAR_SUFFIXES = (".vrm", ".glb")   # VRM avatars, binary glTF: live/body/vrm.py


def list_rigs() -> tuple[str, ...]:
    """Names of the bundled rigs, sorted."""
    return tuple(sorted(p.stem for p in rigs_dir().glob("*.yaml")))


def load_rig_file(name_or_path: str | Path) -> Rig:
    """A bundled rig by name ('adult', 'child', 'tall') or a rig YAML file
    (``live.body.rigs.load_rig`` also takes a VRM avatar).

    Raises RigError with a one-line message naming the file and the problem."""
    text = str(name_or_path)
    looks_like_path = isinstance(name_or_path, Path) or "/" in text or "\\" in text \
        or text.endswith((".yaml", ".yml"))
    if looks_like_path:
        path = Path(name_or_path)
    else:
        path = rigs_dir() / f"{text}.yaml"
        if not path.is_file():
            raise RigError(f"unknown rig {text!r}: choose one of {', '.join(list_rigs())} "
                           f"or give a path to a rig YAML file")
    data = load_yaml(path, RigError)
    try:
        return _build(data, path)
    except _Bad as bad:
        raise RigError(f"{path}: {bad}") from None


class _Bad(Exception):
    """A problem in a rig document; load_rig prefixes the file name."""


def _vec3(value: Any, what: str) -> tuple[float, float, float]:
    ok = isinstance(value, list) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for v in value)
    if not ok:
        raise _Bad(f"{what} must be a list of 3 finite numbers (metres), got {value!r}")
    return (float(value[0]), float(value[1]), float(value[2]))


def _build(data: Any, path: Path) -> Rig:
    if not isinstance(data, dict):
        raise _Bad("the top level must be a mapping with name, limits and joints")
    _no_extra(data, _TOP_KEYS, "")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise _Bad("name must be a non-empty string")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints:
        raise _Bad("joints must be a list of {name, parent, offset, unity} mappings")
    by_name: dict[str, dict[str, Any]] = {}
    for k, j in enumerate(joints):
        if not isinstance(j, dict) or not isinstance(j.get("name"), str):
            raise _Bad(f"joints[{k}] must be a mapping with a string name")
        if j["name"] in by_name:
            raise _Bad(f"joint {j['name']} is given twice")
        _no_extra(j, _JOINT_KEYS, f"joint {j['name']}: ")
        by_name[j["name"]] = j
    unknown = [jn for jn in by_name if jn not in LOA2_HAND_PARENT]
    if unknown:
        raise _Bad(f"unknown joint {unknown[0]!r}: an H-Anim LOA1 rig has exactly "
                   f"{', '.join(LOA1_JOINTS)}, and may add LOA2's finger joints "
                   f"(l_thumb1..3, l_index1..3, ..., r_pinky1..3)")
    missing = [jn for jn in LOA1_JOINTS if jn not in by_name]
    if missing:
        raise _Bad(f"missing joint {missing[0]} (an H-Anim LOA1 rig has all 18)")
    fingers = [jn for jn in FINGER_JOINTS if jn in by_name]
    if fingers and len(fingers) != len(FINGER_JOINTS):
        absent = next(jn for jn in FINGER_JOINTS if jn not in by_name)
        raise _Bad(f"missing joint {absent}: a rig with fingers has all {len(FINGER_JOINTS)} "
                   f"finger joints")
    names = LOA2_HAND_JOINTS if fingers else LOA1_JOINTS
    leaves = FINGER_TIPS | LOA1_LEAVES if fingers else LOA1_LEAVES
    tips = leaves | {"l_wrist", "r_wrist"}     # a wrist keeps its hand's tip with fingers too
    _check_tree(by_name)
    offsets = [_vec3(by_name[jn].get("offset"), f"joint {jn}: offset") for jn in names]
    bones = [by_name[jn].get("unity") for jn in names]
    for jn, bone in zip(names, bones, strict=True):
        if bone is not None and bone not in HUMAN_BODY_BONES:
            raise _Bad(f"joint {jn}: unity {bone!r} is not a Unity HumanBodyBones name")
        if bone is not None and bones.count(bone) > 1:
            raise _Bad(f"unity bone {bone} is given to two joints")
        if jn in leaves and "end_site" not in by_name[jn]:
            raise _Bad(f"joint {jn}: a leaf needs an end_site offset (its tip)")
        if jn not in tips and "end_site" in by_name[jn]:
            raise _Bad(f"joint {jn}: only leaves have an end_site")
    ends = [_vec3(by_name[jn]["end_site"], f"joint {jn}: end_site") if jn in tips else None
            for jn in names]
    for jn in ("l_elbow", "l_wrist", "r_elbow", "r_wrist"):
        if math.dist(offsets[LOA1_JOINTS.index(jn)], (0.0, 0.0, 0.0)) < _MIN_ARM_BONE:
            raise _Bad(f"joint {jn}: the arm bone ending here is shorter than 1 cm")
    return Rig(name=name, joints=names,
               parents=tuple(-1 if LOA2_HAND_PARENT[j] is None
                             else names.index(LOA2_HAND_PARENT[j]) for j in names),
               offsets=np.array(offsets), unity_bones=tuple(bones),
               end_sites=tuple(ends), elbow_flexion=_limits(data.get("limits")),
               source=str(path), volume_radii=_body(data.get("body")),
               wrist_bend=_wrist_limit(data.get("limits")))


def _body(body: Any) -> dict[str, float] | None:
    if body is None:
        return None
    if not isinstance(body, dict):
        raise _Bad("body must be a mapping of capsule radii in metres")
    _no_extra(body, frozenset(_VOLUME_SHARES), "body: ")
    out = {}
    for key, value in body.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not 0.005 <= float(value) <= 0.5:
            raise _Bad(f"body.{key} must be a radius in metres between 0.005 and 0.5, not {value!r}")
        out[str(key)] = float(value)
    return out


def _no_extra(mapping: dict[Any, Any], allowed: frozenset[str], where: str) -> None:
    extra = sorted(set(map(str, mapping)) - allowed)
    if extra:
        raise _Bad(f"{where}unknown key {extra[0]!r} (allowed: {', '.join(sorted(allowed))})")


def _check_tree(by_name: dict[str, dict[str, Any]]) -> None:
    """A single root, parents that exist, no cycle, then the LOA1 shape itself."""
    roots = [jn for jn, j in by_name.items() if j.get("parent") is None]
    if roots != ["HumanoidRoot"]:
        raise _Bad(f"exactly one joint, HumanoidRoot, must have parent null (found {roots or 'none'})")
    for jn, j in by_name.items():
        parent = j.get("parent")
        if parent is not None and parent not in by_name:
            raise _Bad(f"joint {jn}: parent {parent!r} is not a joint of this rig")
    for jn in by_name:
        chain, cur = [jn], by_name[jn].get("parent")
        while cur is not None:
            if cur in chain:
                loop = chain[chain.index(cur):] + [cur]
                raise _Bad(f"the hierarchy has a cycle: {' -> '.join(loop)}")
            chain.append(cur)
            cur = by_name[cur].get("parent")
    for jn in by_name:
        if by_name[jn].get("parent") != LOA2_HAND_PARENT[jn]:
            raise _Bad(f"joint {jn}: parent must be {LOA2_HAND_PARENT[jn]} in H-Anim LOA1, "
                       f"not {by_name[jn].get('parent')}")


def _wrist_limit(limits: Any) -> float:
    deg = (limits or {}).get("wrist_bend_deg", _DEFAULT_WRIST_DEG) if isinstance(limits, dict) \
        else _DEFAULT_WRIST_DEG
    if isinstance(deg, bool) or not isinstance(deg, (int, float)) or not 0.0 <= deg <= 80.0:
        raise _Bad(f"limits.wrist_bend_deg must be a number of degrees in [0, 80], got {deg!r}")
    return math.radians(float(deg))


def _limits(limits: Any) -> tuple[float, float]:
    limits = {} if limits is None else limits
    if not isinstance(limits, dict):
        raise _Bad("limits must be a mapping")
    _no_extra(limits, _LIMIT_KEYS, "limits: ")
    lo_hi = limits.get("elbow_flexion_deg", list(_DEFAULT_ELBOW_DEG))
    ok = isinstance(lo_hi, list) and len(lo_hi) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in lo_hi) \
        and 0.0 <= lo_hi[0] < lo_hi[1] <= 175.0
    if not ok:
        raise _Bad(f"limits.elbow_flexion_deg must be [lo, hi] with 0 <= lo < hi <= 175, "
                   f"got {lo_hi!r}")
    return (math.radians(lo_hi[0]), math.radians(lo_hi[1]))
