"""VMC protocol frames (protocol.vmc.info), as OSC datagrams; pure, no sockets.

We are a Performer sending to a Marionette (DESIGN §6). One frame is::

    /VMC/Ext/OK 1             (i)      loaded; in the first frame, then every status_interval_s
    /VMC/Ext/T  time          (f)      the performer's time, with OK
    /VMC/Ext/Root/Pos "root" px py pz qx qy qz qw          (s + 7 f)
    /VMC/Ext/Bone/Pos NAME   px py pz qx qy qz qw          (s + 7 f) per mapped joint
    /VMC/Ext/Blend/Apply      ()       ends the frame (VMCLiveLink pushes on it)

Bone positions are the rig's rest-pose offsets from the parent joint (bone
local, never zeros: receivers collapse a skeleton of zeros); rotations are the
pose's local T-pose-relative rotations. Every float is float32 (type tag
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
    osc_message(address, *args), pack_bundles(messages, limit)   OSC 1.0 helpers
"""
from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

# --- OSC 1.0 primitives (big-endian, 4-byte aligned) --------------------------

BUNDLE_HEADER = b"#bundle\x00" + struct.pack(">Q", 1)  # time tag 1 = immediately
BUNDLE_OVERHEAD = len(BUNDLE_HEADER)
DEFAULT_BUNDLE_LIMIT = 1200


def osc_string(text: str) -> bytes:
    raw = text.encode("utf-8") + b"\x00"
    return raw + b"\x00" * (-len(raw) % 4)


def osc_message(address: str, *args: int | float | str) -> bytes:
    """One OSC message; ints as ``i``, floats as float32 ``f`` (never ``d``), str as ``s``."""
    tags = [","]
    payload: list[bytes] = []
    for arg in args:
        if isinstance(arg, (int, np.integer)):  # bool too: True is 1
            tags.append("i")
            payload.append(struct.pack(">i", int(arg)))
        elif isinstance(arg, (float, np.floating)):
            tags.append("f")
            payload.append(struct.pack(">f", float(arg)))
        elif isinstance(arg, str):
            tags.append("s")
            payload.append(osc_string(arg))
        else:
            raise TypeError(f"OSC argument of unsupported type {type(arg).__name__}")
    return osc_string(address) + osc_string("".join(tags)) + b"".join(payload)


def pack_bundles(messages: Sequence[bytes], limit: int = DEFAULT_BUNDLE_LIMIT) -> list[bytes]:
    """Pack messages in order into as few bundles of at most ``limit`` bytes as
    fit; a message too big for any bundle goes alone, unbundled."""
    out: list[bytes] = []
    parts: list[bytes] = [BUNDLE_HEADER]
    size = BUNDLE_OVERHEAD
    for msg in messages:
        need = 4 + len(msg)
        if BUNDLE_OVERHEAD + need > limit:
            if len(parts) > 1:
                out.append(b"".join(parts))
                parts, size = [BUNDLE_HEADER], BUNDLE_OVERHEAD
            out.append(msg)
            continue
        if size + need > limit:
            out.append(b"".join(parts))
            parts, size = [BUNDLE_HEADER], BUNDLE_OVERHEAD
        parts.append(struct.pack(">i", len(msg)))
        parts.append(msg)
        size += need
    if len(parts) > 1:
        out.append(b"".join(parts))
    return out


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


def quat_multiply(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    """Hamilton product ``a * b`` of (x, y, z, w) quaternions (apply b, then a).
    Plain floats: for one quaternion this beats numpy's per-call overhead."""
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def quat_rotate(q: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """Rotate the vector ``v`` by the unit quaternion ``q`` (x, y, z, w)."""
    x, y, z, w = (float(c) for c in q)
    vx, vy, vz = (float(c) for c in v)
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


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
        for row in folded:
            rest[row] = offsets[0] + offsets[index[row]]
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
            folded_offsets=tuple(tuple(float(c) for c in offsets[index[row]]) for row in folded),
        )


_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def frame_values(layout: VmcLayout, root_position: Any, rotations: Any) -> np.ndarray:
    """The (1 + m, 7) big-endian float32 rows of one frame, Root/Pos first, in
    Unity axes. Non-finite rotations become identity, a non-finite root the rest."""
    rot = np.asarray(rotations, dtype=float)
    if rot.ndim != 2 or rot.shape[1] != 4:
        raise ValueError(f"one frame's rotations must be (n, 4), got {rot.shape}")
    root = np.asarray(root_position, dtype=float)
    if not np.isfinite(root).all():
        root = layout.root_rest
    rows = np.empty((len(layout.joint_index) + 1, 7))
    rows[0, 3:] = _IDENTITY
    rows[1:, :3] = layout.rest
    rows[1:, 3:] = rot[layout.joint_index]
    if not np.isfinite(rows[1:, 3:]).all():
        bad = ~np.isfinite(rows[1:, 3:]).all(axis=1)
        rows[1:][bad, 3:] = _IDENTITY
    if layout.root_mapped:
        rows[0, :3] = 0.0
        rows[1, :3] = root  # the root joint is row 1: its position is the root's
    else:
        rows[0, :3] = root - layout.root_rest
        r0 = rot[0] if np.isfinite(rot[0]).all() else _IDENTITY
        for row, offset in zip(layout.folded, layout.folded_offsets, strict=True):
            rows[row + 1, :3] = layout.root_rest + quat_rotate(r0, offset)
            rows[row + 1, 3:] = quat_multiply(r0, rows[row + 1, 3:])
    rows *= _SIGNS7
    rows += 0.0  # -0.0 -> 0.0: the same value, but receivers' logs read better
    return rows.astype(">f4")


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
        messages.append(_TIME_PREFIX + struct.pack(">f", t if math.isfinite(t) else 0.0))
    messages.append(layout.root_prefix + raw[:28])
    for i, prefix in enumerate(layout.bone_prefixes, start=1):
        messages.append(prefix + raw[28 * i:28 * i + 28])
    messages.append(_MSG_APPLY)
    if not bundled:
        return messages
    return pack_bundles(messages, bundle_limit)


class VmcEncoder:
    """Encodes Poses of one rig, sending OK/T in the first frame and then at
    least every ``status_interval_s`` of the ``t`` it is given (no clock reads)."""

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

    def encode(self, pose: Any, t: float) -> list[bytes]:
        """Datagrams for one frame of ``pose`` (``root_position`` (3,), ``rotations`` (n, 4))."""
        status = self._next_status is None or t >= self._next_status or t < self._next_status - 2 * self.status_interval_s
        if status:
            self._next_status = t + self.status_interval_s
        return encode_frame(self.layout, pose.root_position, pose.rotations, t,
                            status, self.bundled, self.bundle_limit)
