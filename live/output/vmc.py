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

from live.body.rotations import quat_multiply_one, quat_rotate_one
from live.body.spine import share_one
from live.output.osc import (
    DEFAULT_BUNDLE_LIMIT,
    FixedPacking,
    osc_message,
    osc_string,
    pack_bundles,
)

# --- handedness ---------------------------------------------------------------

POSITION_TO_UNITY = np.array([-1.0, 1.0, 1.0])
ROTATION_TO_UNITY = np.array([1.0, -1.0, -1.0, 1.0])
_SIGNS7 = np.concatenate([POSITION_TO_UNITY, ROTATION_TO_UNITY])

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
    folded_offsets: tuple[tuple[float, float, float], ...]  # their rest offsets from the root
    extra: int = 0                 # trailing rows sent at rest with no rotation (below)
    spine: int = -1                # the rig joint whose rotation is shared (vl5), or -1
    shared_rows: tuple[int, ...] = ()   # rows (Spine's, Chest's ...) each sent its share
    blank: np.ndarray = field(init=False, repr=False, compare=False)  # a frame's rows before its pose
    _py: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # what frame_bytes reads

    def __post_init__(self) -> None:
        blank = np.empty((len(self.rest) + 1, 7))
        blank[:, 3:] = _IDENTITY
        blank[0, :3] = 0.0
        blank[1:, :3] = self.rest
        blank.flags.writeable = False
        object.__setattr__(self, "blank", blank)
        shared = frozenset(self.shared_rows)
        own = tuple((row + 1, j) for row, j in enumerate(self.joint_index.tolist()) if row not in shared)
        object.__setattr__(self, "_py", (blank.tolist(), own, tuple(r + 1 for r in self.shared_rows),
                                         tuple(self.root_rest.tolist()),
                                         struct.Struct(f">{blank.size}f")))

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
            folded_offsets=tuple(_point(offsets[index[row]]) for row in folded),
            extra=len(extra),
            spine=spine,
            shared_rows=shared,
        )


_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_IDENTITY_PY = (0.0, 0.0, 0.0, 1.0)


def _point(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def frame_values(layout: VmcLayout, root_position: Any, rotations: Any) -> np.ndarray:
    """The (1 + m, 7) big-endian float32 rows of one frame, Root/Pos first, in
    Unity axes. Non-finite rotations become identity, a non-finite root the rest."""
    rot = np.asarray(rotations, dtype=float)
    if rot.ndim != 2 or rot.shape[1] != 4:
        raise ValueError(f"one frame's rotations must be (n, 4), got {rot.shape}")
    root = np.asarray(root_position, dtype=float)
    if not _finite(root):
        root = layout.root_rest
    m = len(layout.joint_index)
    rows = layout.blank.copy()       # identity rotations, rest positions
    rows[1:m + 1, 3:] = rot[layout.joint_index]
    if layout.shared_rows:
        rows[[r + 1 for r in layout.shared_rows], 3:] = share_one(
            rot[layout.spine], len(layout.shared_rows))
    if not _finite(rows[1:, 3:]):
        bad = ~np.isfinite(rows[1:, 3:]).all(axis=1)
        rows[1:][bad, 3:] = _IDENTITY
    if layout.root_mapped:
        rows[0, :3] = 0.0
        rows[1, :3] = root  # the root joint is row 1: its position is the root's
    else:
        rows[0, :3] = root - layout.root_rest
        r0 = rot[0].tolist() if _finite(rot[0]) else _IDENTITY_PY
        rx, ry, rz = layout.root_rest.tolist()
        for row, offset in zip(layout.folded, layout.folded_offsets, strict=True):
            x, y, z = quat_rotate_one(r0, offset)
            rows[row + 1] = (rx + x, ry + y, rz + z, *quat_multiply_one(r0, rows[row + 1, 3:].tolist()))
    rows *= _SIGNS7
    rows += 0.0  # -0.0 -> 0.0: the same value, but receivers' logs read better
    return rows.astype(">f4")


def frame_bytes(layout: VmcLayout, root_position: Any, rotations: Any) -> bytes:
    """``frame_values(...).tobytes()`` to the byte, in plain floats and one
    ``struct.pack``: the encoder's path. The frame thread encodes each frame
    once, with caches cold from the threads that ran since the last, where
    numpy's dozen small calls cost 270 us against 170 us for these lists
    (this machine; warm, both about 65 us)."""
    rot = np.asarray(rotations, dtype=float)
    if rot.ndim != 2 or rot.shape[1] != 4:
        raise ValueError(f"one frame's rotations must be (n, 4), got {rot.shape}")
    blank, own, shared, root_rest, packer = layout._py
    isfinite = math.isfinite
    q = rot.tolist()
    x, y, z = np.asarray(root_position, dtype=float).reshape(3).tolist()
    if not (isfinite(x) and isfinite(y) and isfinite(z)):
        x, y, z = root_rest
    rows = [row[:] for row in blank]
    for row, j in own:
        rows[row][3:] = q[j]
    if shared:
        share = share_one(q[layout.spine], len(shared))
        for row in shared:
            rows[row][3:] = share
    for row in rows:
        if not (isfinite(row[3]) and isfinite(row[4]) and isfinite(row[5]) and isfinite(row[6])):
            row[3:] = _IDENTITY_PY
    if layout.root_mapped:
        rows[0][:3] = (0.0, 0.0, 0.0)
        rows[1][:3] = (x, y, z)
    else:
        rx, ry, rz = root_rest
        rows[0][:3] = (x - rx, y - ry, z - rz)
        r0 = q[0] if all(isfinite(v) for v in q[0]) else _IDENTITY_PY
        for row, offset in zip(layout.folded, layout.folded_offsets, strict=True):
            ox, oy, oz = quat_rotate_one(r0, offset)
            rows[row + 1] = [rx + ox, ry + oy, rz + oz, *quat_multiply_one(r0, rows[row + 1][3:])]
    flat: list[float] = []
    for px, py, pz, qx, qy, qz, qw in rows:    # to Unity axes; + 0.0 makes -0.0 0.0, as frame_values
        flat += (-px + 0.0, py + 0.0, pz + 0.0, qx + 0.0, -qy + 0.0, -qz + 0.0, qw + 0.0)
    try:
        return packer.pack(*flat)
    except OverflowError:                       # beyond float32: numpy's inf, as frame_values gives
        return frame_values(layout, root_position, rotations).tobytes()


def _finite(a: np.ndarray) -> bool:
    """Whether every number of ``a`` is finite: the sum of their sizes is
    (two calls, where ``isfinite(a).all()`` costs about twice as much; a sum
    that overflows is asked again, number by number)."""
    return math.isfinite(np.add.reduce(np.abs(a), axis=None)) or bool(np.isfinite(a).all())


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
    raw = frame_values(layout, root_position, rotations).tobytes()
    messages: list[bytes] = []
    if status:
        messages.append(_MSG_OK)
        messages.append(_TIME_PREFIX + struct.pack(">f", _stream_time(t)))
    messages.append(layout.root_prefix + raw[:28])
    for i, prefix in enumerate(layout.bone_prefixes, start=1):
        messages.append(prefix + raw[28 * i:28 * i + 28])
    messages.append(_MSG_APPLY)
    if not bundled:
        return messages
    return pack_bundles(messages, bundle_limit)


class VmcEncoder:
    """Encodes Poses of one rig, sending OK/T in the first frame and then at
    least every ``status_interval_s`` of the ``t`` it is given (no clock reads).
    The datagrams are :func:`encode_frame`'s, byte for byte; the packing of a
    frame with and without OK/T is worked out once (live.output.osc.FixedPacking)."""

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
        layout = self.layout
        heads = [layout.root_prefix, *layout.bone_prefixes, _MSG_APPLY]
        tails = [28] * (len(heads) - 1) + [0]
        self._plain = FixedPacking(heads, tails, bundled, bundle_limit)
        self._status = FixedPacking([_MSG_OK, _TIME_PREFIX, *heads], [0, 4, *tails], bundled,
                                    bundle_limit)

    def encode(self, pose: Any, t: float) -> list[bytes]:
        """Datagrams for one frame of ``pose`` (``root_position`` (3,), ``rotations`` (n, 4))."""
        status = self._next_status is None or t >= self._next_status or t < self._next_status - 2 * self.status_interval_s
        if status:
            self._next_status = t + self.status_interval_s
        raw = frame_bytes(self.layout, pose.root_position, pose.rotations)
        if not status:
            return self._plain.pack(raw)
        return self._status.pack(struct.pack(">f", _stream_time(t)) + raw)
