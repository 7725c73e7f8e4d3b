"""VMC protocol frames (protocol.vmc.info), as OSC datagrams; pure, no sockets.

We are a Performer sending to a Marionette (docs/DESIGN.md §6.1). One frame is::

    /VMC/Ext/OK 1             (i)      loaded; in the first frame, then every status_interval_s
    /VMC/Ext/T  time          (f)      seconds since the stream started (>= 0), with OK
    /VMC/Ext/Root/Pos "root" px py pz qx qy qz qw          (s + 7 f)
    /VMC/Ext/Bone/Pos NAME   px py pz qx qy qz qw          (s + 7 f) per mapped joint
    /VMC/Ext/Blend/Apply      ()       ends the frame (VMCLiveLink pushes on it)

Bone positions are the rig's rest-pose offsets from the parent joint (bone
local, never zeros: receivers collapse a skeleton of zeros); rotations are the
pose's local T-pose-relative rotations. A VRM avatar's rig also sends the
avatar's Chest/UpperChest/Neck/Shoulder bones, Chest and UpperChest with a
share of the spine's bend, the rest at rest (docs/RECEIVERS.md). Every float is float32 (type tag
``f``; EVMC4U drops doubles). Unity is left-handed: from H-Anim a position
becomes ``(-x, y, z)`` and a rotation ``(qx, -qy, -qz, qw)``.

Bundled mode packs the messages into OSC bundles (time tag "immediately"),
each datagram at most ``bundle_limit`` bytes, so a frame of 17 bones goes out
as two bundles with Blend/Apply in the last. Unbundled mode returns one
datagram per message, for receivers that reject bundles.

API::

    VmcLayout.for_rig(rig)                      constant parts of a frame, precomputed
    encode_frame(layout, root_position, rotations, t, status, bundled, limit) -> list[bytes]
    VmcEncoder(rig, bundled=True, bundle_limit=1200, status_interval_s=1.0)
        .encode(pose, t) -> list[bytes]         decides when OK/T are due
"""
from __future__ import annotations

import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from live.body.rotations import mul, rotate
from live.body.spine import share_one
from live.jit import kernel
from live.output.osc import DEFAULT_BUNDLE_LIMIT, FixedPacking, osc_message, osc_string

# --- handedness ---------------------------------------------------------------

POSITION_TO_UNITY = np.array([-1.0, 1.0, 1.0])
ROTATION_TO_UNITY = np.array([1.0, -1.0, -1.0, 1.0])
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])

ADDR_OK = "/VMC/Ext/OK"
ADDR_TIME = "/VMC/Ext/T"
ADDR_ROOT = "/VMC/Ext/Root/Pos"
ADDR_BONE = "/VMC/Ext/Bone/Pos"
ADDR_APPLY = "/VMC/Ext/Blend/Apply"

_MSG_OK = osc_message(ADDR_OK, 1)
_MSG_APPLY = osc_message(ADDR_APPLY)
_TIME_PREFIX = osc_string(ADDR_TIME) + osc_string(",f")
_SEVEN_F = ",sfffffff"


def _unity_bones(rig: Any) -> list[tuple[int, str]]:
    """(joint index, Unity bone name) for each mapped joint, in rig order."""
    bones = rig.unity_bones
    pairs: list[tuple[int, str]] = []
    for index, joint in enumerate(rig.joints):
        if isinstance(bones, Mapping):
            bone = bones.get(joint)
        else:
            bone = bones[index] if index < len(bones) else None
        if bone:
            pairs.append((index, str(bone)))
    return pairs


@dataclass(frozen=True, slots=True)
class VmcLayout:
    """What does not change between frames of one rig: bone names, OSC
    prefixes (address, type tag, name), rest positions (H-Anim axes).

    The character frame's origin (the floor under the root) is the avatar's
    root. The rig's HumanoidRoot is not a Unity bone: a mapped joint hanging
    from it (sacroiliac -> Hips) gets the root folded in, its position
    ``rest_root + R_root * offset`` and rotation ``R_root * R_joint``, and
    Root/Pos carries the root's displacement from rest with no rotation. So a
    rest pose reproduces Unity's rest hierarchy, and the pelvis pivots where
    it should.
    """

    joint_index: np.ndarray        # (m,) indices of the mapped joints in the rig
    bone_names: tuple[str, ...]
    root_prefix: bytes             # Root/Pos message up to its floats
    bone_prefixes: tuple[bytes, ...]
    rest: np.ndarray               # (m, 3) rest local positions (H-Anim axes), never zero
    root_rest: np.ndarray          # (3,) the HumanoidRoot's rest position
    root_mapped: bool              # HumanoidRoot itself is a Unity bone
    folded: tuple[int, ...]        # rows (into joint_index) whose parent is the unmapped root
    folded_offsets: np.ndarray     # (k, 3) their rest offsets from the root
    extra: int = 0                 # trailing rows sent at rest with no rotation (below)
    spine: int = -1                # the rig joint whose rotation is shared (vl5), or -1
    shared_rows: tuple[int, ...] = ()   # rows (Spine's, Chest's ...) each sent its share
    blank: np.ndarray = field(init=False, repr=False, compare=False)  # a frame's rows before its pose
    # (row, joint) of each row that takes its joint's rotation; the rows that take a share
    own: np.ndarray = field(init=False, repr=False, compare=False)
    shared: np.ndarray = field(init=False, repr=False, compare=False)
    folded_at: np.ndarray = field(init=False, repr=False, compare=False)   # ``folded`` as an array

    def __post_init__(self) -> None:
        blank = np.empty((len(self.rest) + 1, 7))
        blank[:, 3:] = _IDENTITY
        blank[0, :3] = 0.0
        blank[1:, :3] = self.rest
        blank.flags.writeable = False
        shared = frozenset(self.shared_rows)
        own = np.array([(row + 1, j) for row, j in enumerate(self.joint_index.tolist())
                        if row not in shared], dtype=np.intp).reshape(-1, 2)
        # derived tables of a frozen record, set once here as its fields
        object.__setattr__(self, "blank", blank)
        object.__setattr__(self, "own", own)
        object.__setattr__(self, "shared", np.array([r + 1 for r in self.shared_rows],
                                                    dtype=np.intp))
        object.__setattr__(self, "folded_at", np.array(self.folded, dtype=np.intp))

    @classmethod
    def for_rig(cls, rig: Any) -> VmcLayout:
        name = getattr(rig, "name", "?")
        pairs = _unity_bones(rig)
        if not pairs:
            raise ValueError(f"rig {name} maps no joint to a Unity bone")
        offsets = np.asarray(rig.offsets, dtype=float)
        parents = list(rig.parents)
        mapped = {i for i, _ in pairs}
        index = np.array([i for i, _ in pairs], dtype=np.intp)
        root_mapped = 0 in mapped
        folded = []
        for row, (j, bone) in enumerate(pairs):
            p = parents[j]
            if j == 0 or p in mapped:
                continue
            if p == 0:
                folded.append(row)
                continue
            raise ValueError(f"rig {name}: bone {bone} hangs from an unmapped joint other than the root")
        rest = offsets[index].copy()
        # A VRM avatar's rig (live/body/vrm.py AvatarRig) gives its own bones'
        # rest offsets, and the bones LOA1 lacks (Chest, Neck, Shoulders...),
        # sent last, at rest or with a share of the spine's bend: every
        # position is the avatar's.
        own = dict(getattr(rig, "vmc_rest", ()))
        for row, (_, bone) in enumerate(pairs):
            if bone in own:
                rest[row] = own[bone]
        extra = tuple(getattr(rig, "vmc_extra_bones", ()))
        pairs += [(-1, bone) for bone, _ in extra]
        rest = np.vstack([rest, np.array([r for _, r in extra], dtype=float).reshape(-1, 3)])
        for row in folded:
            rest[row] = offsets[0] + offsets[index[row]]
        # Spine, Chest and UpperChest share the bend (live/body/spine.py)
        names = [bone for _, bone in pairs]
        shared: tuple[int, ...]
        shares = tuple(b for b in getattr(rig, "vmc_spine_shares", ()) if b in names)
        spine, shared = -1, ()
        if shares and "Spine" in names:
            row = names.index("Spine")
            spine = int(index[row])
            shared = (row, *(names.index(b) for b in shares))
        zero = [bone for (_, bone), r in zip(pairs, rest, strict=True) if not r.any()]
        if zero:
            raise ValueError(f"rig {name}: bones with a zero rest position: {', '.join(zero)}")
        prefix = osc_string(ADDR_BONE) + osc_string(_SEVEN_F)
        return cls(
            joint_index=index,
            bone_names=tuple(bone for _, bone in pairs),
            root_prefix=osc_string(ADDR_ROOT) + osc_string(_SEVEN_F) + osc_string("root"),
            bone_prefixes=tuple(prefix + osc_string(bone) for _, bone in pairs),
            rest=rest,
            root_rest=offsets[0].copy(),
            root_mapped=root_mapped,
            folded=tuple(folded),
            folded_offsets=offsets[index[list(folded)]].reshape(-1, 3),
            extra=len(extra),
            spine=spine,
            shared_rows=shared,
        )


def frame_values(layout: VmcLayout, root_position: Any, rotations: Any) -> np.ndarray:
    """The (1 + m, 7) big-endian float32 rows of one frame, Root/Pos first, in
    Unity axes. Non-finite rotations become identity, a non-finite root the rest."""
    rot = np.ascontiguousarray(rotations, dtype=float)
    if rot.ndim != 2 or rot.shape[1] != 4:
        raise ValueError(f"one frame's rotations must be (n, 4), got {rot.shape}")
    rows = np.empty(layout.blank.shape)
    _frame_rows(layout.blank, layout.own, layout.shared, layout.spine, layout.root_mapped,
                layout.folded_at, layout.folded_offsets, layout.root_rest,
                rot, np.asarray(root_position, dtype=float).reshape(3), rows)
    return rows.astype(">f4")


def frame_bytes(layout: VmcLayout, root_position: Any, rotations: Any) -> bytes:
    """``frame_values`` as the bytes the messages carry, in order."""
    return frame_values(layout, root_position, rotations).tobytes()


@kernel
def _frame_rows(blank: np.ndarray, own: np.ndarray, shared: np.ndarray, spine: int,
                root_mapped: bool, folded: np.ndarray, folded_offsets: np.ndarray,
                root_rest: np.ndarray, rot: np.ndarray, root: np.ndarray, out: np.ndarray) -> None:
    """One frame's rows (position, rotation) into ``out``: each bone's own
    rotation or its share of the spine's, non-finite rotations as identity,
    the root folded into the bones hanging from it, then Unity's axes."""
    # element by element: an array assigned to a slice compiles numba's
    # broadcasting setitem, seconds on the first run (docs/DESIGN.md §7)
    for row in range(out.shape[0]):
        for c in range(out.shape[1]):
            out[row, c] = blank[row, c]
    for k in range(own.shape[0]):
        for c in range(4):
            out[own[k, 0], 3 + c] = rot[own[k, 1], c]
    if shared.size:
        s = share_one(rot[spine], shared.size)
        for row in shared:
            out[row, 3], out[row, 4], out[row, 5], out[row, 6] = s
    for row in range(1, out.shape[0]):
        if not (math.isfinite(out[row, 3]) and math.isfinite(out[row, 4])
                and math.isfinite(out[row, 5]) and math.isfinite(out[row, 6])):
            out[row, 3], out[row, 4], out[row, 5], out[row, 6] = 0.0, 0.0, 0.0, 1.0
    x, y, z = root[0], root[1], root[2]
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        x, y, z = root_rest[0], root_rest[1], root_rest[2]
    if root_mapped:
        out[0, 0], out[0, 1], out[0, 2] = 0.0, 0.0, 0.0
        out[1, 0], out[1, 1], out[1, 2] = x, y, z  # the root joint is row 1
    else:
        out[0, 0], out[0, 1], out[0, 2] = x - root_rest[0], y - root_rest[1], z - root_rest[2]
        r0 = (rot[0, 0], rot[0, 1], rot[0, 2], rot[0, 3])
        if not (math.isfinite(r0[0]) and math.isfinite(r0[1]) and math.isfinite(r0[2])
                and math.isfinite(r0[3])):
            r0 = (0.0, 0.0, 0.0, 1.0)
        for k in range(folded.shape[0]):
            row = folded[k] + 1
            ox, oy, oz = rotate(r0, folded_offsets[k])
            q = mul(r0, out[row, 3:])
            out[row, 0], out[row, 1], out[row, 2] = root_rest[0] + ox, root_rest[1] + oy, \
                root_rest[2] + oz
            out[row, 3], out[row, 4], out[row, 5], out[row, 6] = q
    for row in range(out.shape[0]):
        # to Unity axes; + 0.0 makes -0.0 0.0 (the same value; receivers' logs read better)
        out[row, 0] = -out[row, 0] + 0.0
        out[row, 4] = -out[row, 4] + 0.0
        out[row, 5] = -out[row, 5] + 0.0
        for c in (1, 2, 3, 6):
            out[row, c] = out[row, c] + 0.0


def _stream_time(t: float) -> float:
    """/VMC/Ext/T counts from the start of the stream: never negative, whatever the caller's clock."""
    return max(t, 0.0) if math.isfinite(t) else 0.0


def encode_frame(
    layout: VmcLayout,
    root_position: Any,
    rotations: Any,
    t: float,
    status: bool = False,
    bundled: bool = True,
    bundle_limit: int = DEFAULT_BUNDLE_LIMIT,
) -> list[bytes]:
    """One frame as datagrams; ``status`` adds ``/VMC/Ext/OK 1`` and ``/VMC/Ext/T t``."""
    return VmcEncoder.packing(layout, status, bundled, bundle_limit).pack(
        _tails(frame_bytes(layout, root_position, rotations), t, status))


def _tails(raw: bytes, t: float, status: bool) -> bytes:
    """Every message's numbers of one frame, in order (FixedPacking's buffer),
    from the frame's ``frame_bytes``."""
    return struct.pack(">f", _stream_time(t)) + raw if status else raw


class VmcEncoder:
    """Encodes Poses of one rig, sending OK/T in the first frame and then at
    least every ``status_interval_s`` of the ``t`` it is given (no clock reads).
    The packing of a frame with and without OK/T is worked out once
    (live.output.osc.FixedPacking), and frames are :func:`encode_frame`'s."""

    def __init__(
        self,
        rig: Any,
        bundled: bool = True,
        bundle_limit: int = DEFAULT_BUNDLE_LIMIT,
        status_interval_s: float = 1.0,
    ) -> None:
        if bundle_limit < 128:
            raise ValueError("bundle_limit must be at least 128 bytes")
        self.layout = VmcLayout.for_rig(rig)
        self.bundled = bundled
        self.bundle_limit = bundle_limit
        self.status_interval_s = status_interval_s
        self._next_status: float | None = None
        self._held: tuple[Any, bytes] | None = None   # a pose whose rows are worked out (hold)
        self._plain = self.packing(self.layout, False, bundled, bundle_limit)
        self._status = self.packing(self.layout, True, bundled, bundle_limit)

    @staticmethod
    def packing(layout: VmcLayout, status: bool, bundled: bool, bundle_limit: int) -> FixedPacking:
        """How a frame's messages are packed into datagrams, with or without OK/T."""
        heads = [layout.root_prefix, *layout.bone_prefixes, _MSG_APPLY]
        tails = [28] * (len(heads) - 1) + [0]
        if status:
            heads, tails = [_MSG_OK, _TIME_PREFIX, *heads], [0, 4, *tails]
        return FixedPacking(heads, tails, bundled, bundle_limit)

    def encode(self, pose: Any, t: float) -> list[bytes]:
        """Datagrams for one frame of ``pose`` (``root_position`` (3,), ``rotations`` (n, 4))."""
        status = self._next_status is None or t >= self._next_status or t < self._next_status - 2 * self.status_interval_s
        if status:
            self._next_status = t + self.status_interval_s
        held = self._held
        raw = held[1] if held is not None and held[0] is pose else \
            frame_bytes(self.layout, pose.root_position, pose.rotations)
        return (self._status if status else self._plain).pack(_tails(raw, t, status))

    def hold(self, pose: Any) -> None:
        """Work out ``pose``'s rows now, for every frame that sends this very
        Pose object: the daemon's ready pose, held while the kernels load,
        encoded then with no kernel call (live/runtime/warm_up.py)."""
        self._held = (pose, frame_bytes(self.layout, pose.root_position, pose.rotations))
