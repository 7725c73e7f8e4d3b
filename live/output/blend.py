"""The face over VMC (live/motion/face.py's Face): eye bones, the breath's
chest and shoulders, and blendshapes; pure, no sockets.

A frame's face follows its body in the same datagrams, before the one
``/VMC/Ext/Blend/Apply`` that ends the frame::

    /VMC/Ext/Bone/Pos LeftEye  px py pz qx qy qz qw   (s + 7 f)  the gaze, from Head
    /VMC/Ext/Bone/Pos RightEye ...
    /VMC/Ext/Bone/Pos Chest ... LeftShoulder ... RightShoulder ...   the breath
    /VMC/Ext/Blend/Val NAME value                     (s f)      one per name, every frame
    /VMC/Ext/Blend/Apply                              ()

Names are VRM 0.x presets by default (what the protocol asks of senders:
``Blink``, ``Blink_L``, ``Blink_R``, ``Joy``, ``Angry``, ``Sorrow``, ``Fun``,
the mouth's ``A I U E O`` at 0: closed), VRM 1.0's (``blink``, ``happy``,
``sad``, ``relaxed``, ``aa``...) under ``vmc.blendshapes: vrm1``; the gaze
also as ``LookUp/LookDown/LookLeft/LookRight`` under ``vmc.look_blendshapes``.

The eyes are leaves: they are sent here, never part of the rig's FK, at a
rest offset from Head in the head's proportions. The breath lifts the chest
(pitch back) and the shoulders; where the body's own messages already carry
Chest and the Shoulders (a VRM avatar's rig), these come after them with the
breath laid over the body's rotation, and a receiver keeps the last value a
frame gives a bone. Bundled, the face's messages join the body's last bundle
while they fit, and Blend/Val and Apply always share one bundle.

    FaceLayout.for_rig(rig, names="vrm0", look=False)
    face_messages(layout, face, rotations) -> list[bytes]      (Apply not included)
    with_face(datagrams, messages, bundled, limit) -> list[bytes]
"""
from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from live.body.rotations import quat_multiply_one
from live.body.spine import share_one
from live.motion.face import EYE_PITCH, EYE_REST_PER_HEAD, EYE_YAW_MAX, Face
from live.output.osc import (
    BUNDLE_HEADER,
    DEFAULT_BUNDLE_LIMIT,
    osc_message,
    osc_string,
    pack_bundles,
)

ADDR_VAL = "/VMC/Ext/Blend/Val"
ADDR_BONE = "/VMC/Ext/Bone/Pos"
MSG_APPLY = osc_message("/VMC/Ext/Blend/Apply")
NAME_SCHEMES = ("vrm0", "vrm1", "off")

# Face field (or a constant 0.0) -> (VRM 0.x preset, VRM 1.0 expression), as data
BLEND_NAMES: tuple[tuple[str, str, str], ...] = (
    ("blink", "Blink", "blink"),
    ("", "Blink_L", "blinkLeft"),
    ("", "Blink_R", "blinkRight"),
    ("joy", "Joy", "happy"),
    ("", "Angry", "angry"),
    ("sorrow", "Sorrow", "sad"),
    ("fun", "Fun", "relaxed"),
    ("", "A", "aa"),
    ("", "I", "ih"),
    ("", "U", "ou"),
    ("", "E", "ee"),
    ("", "O", "oh"),
)
# the gaze as blendshapes: (name VRM 0, VRM 1, which angle, its sign)
LOOK_NAMES: tuple[tuple[str, str, str, float], ...] = (
    ("LookUp", "lookUp", "pitch", 1.0),
    ("LookDown", "lookDown", "pitch", -1.0),
    ("LookLeft", "lookLeft", "yaw", 1.0),
    ("LookRight", "lookRight", "yaw", -1.0),
)
LOOK_FULL = {"yaw": EYE_YAW_MAX, "pitch": max(-EYE_PITCH[0], EYE_PITCH[1])}  # weight 1 at this angle

CHEST_PER_SPINE = 0.35      # a rig without Chest: it sits this share of the way to the neck
SHOULDER_PER_ARM = 0.35     # ... its Shoulders this share of the way from there to the arm
CHEST_LIFT = math.radians(1.2)     # the chest's pitch back at the top of a breath (depth 1)
SHOULDER_LIFT = math.radians(2.0)  # the shoulders' rise


def _axis_quat(axis: int, angle: float) -> tuple[float, float, float, float]:
    q = [0.0, 0.0, 0.0, math.cos(0.5 * angle)]
    q[axis] = math.sin(0.5 * angle)
    return (q[0], q[1], q[2], q[3])


def eye_rotation(yaw: float, pitch: float) -> tuple[float, float, float, float]:
    """The eyes' local rotation (H-Anim axes) turning their +z gaze by ``yaw``
    toward +x (the avatar's left) and by ``pitch`` up."""
    return quat_multiply_one(_axis_quat(1, yaw), _axis_quat(0, -pitch))


def _unity(p: Sequence[float], q: Sequence[float]) -> tuple[float, ...]:
    return (-p[0] + 0.0, p[1] + 0.0, p[2] + 0.0, q[0] + 0.0, -q[1] + 0.0, -q[2] + 0.0, q[3] + 0.0)


@dataclass(frozen=True, slots=True)
class FaceLayout:
    """What does not change between frames: bone prefixes and rest offsets
    (H-Anim axes), the blendshapes' message heads and which Face field each sends."""

    eye_prefixes: tuple[bytes, bytes]
    eye_rest: tuple[tuple[float, float, float], tuple[float, float, float]]
    breath_prefixes: tuple[bytes, bytes, bytes]          # Chest, LeftShoulder, RightShoulder
    breath_rest: tuple[tuple[float, float, float], ...]
    chest_share: tuple[int, int]       # (the rig's spine joint, shares) if the body sends Chest, else (-1, 0)
    blend: tuple[tuple[bytes, str], ...]                 # (message head, Face field or "")
    look: tuple[tuple[bytes, str, float], ...]

    @classmethod
    def for_rig(cls, rig: Any, names: str = "vrm0", look: bool = False) -> FaceLayout:
        if names not in NAME_SCHEMES:
            raise ValueError(f"blendshape names must be one of {', '.join(NAME_SCHEMES)}, not {names!r}")
        head = rig.index("skullbase")
        tip = rig.end_sites[head] or (0.0, 0.2, 0.0)
        size = math.dist(tip, (0.0, 0.0, 0.0))
        ex, ey, ez = (v * size for v in EYE_REST_PER_HEAD)
        prefix = osc_string(ADDR_BONE) + osc_string(",sfffffff")
        extra = dict(getattr(rig, "vmc_extra_bones", ()))
        offsets = rig.offsets
        neck = tuple(float(v) for v in offsets[head])
        arm = tuple(float(v) for v in offsets[rig.index("l_shoulder")])
        chest = extra.get("Chest", tuple(CHEST_PER_SPINE * v for v in neck))
        left = extra.get("LeftShoulder", tuple(SHOULDER_PER_ARM * (a - c) for a, c in zip(arm, chest, strict=True)))
        right = extra.get("RightShoulder", (-left[0], left[1], left[2]))
        shares = tuple(getattr(rig, "vmc_spine_shares", ()))
        chest_share = ((rig.index("vl5"), 1 + len(shares)) if "Chest" in shares else (-1, 0))
        col = 1 if names == "vrm0" else 2
        val = osc_string(ADDR_VAL) + osc_string(",sf")
        blend = () if names == "off" else tuple((val + osc_string(row[col]), row[0]) for row in BLEND_NAMES)
        looks = () if names == "off" or not look else tuple(
            (val + osc_string(str(row[col - 1])), str(row[2]), float(row[3])) for row in LOOK_NAMES)
        return cls((prefix + osc_string("LeftEye"), prefix + osc_string("RightEye")),
                   ((ex, ey, ez), (-ex, ey, ez)),
                   (prefix + osc_string("Chest"), prefix + osc_string("LeftShoulder"),
                    prefix + osc_string("RightShoulder")),
                   (tuple(chest), tuple(left), tuple(right)), chest_share, blend, looks)


_BONE = struct.Struct(">7f")
_VALUE = struct.Struct(">f")


def _clip01(v: float) -> float:
    return 0.0 if not v > 0.0 else (1.0 if v > 1.0 else v)


def face_messages(layout: FaceLayout, face: Face, rotations: Any = None) -> list[bytes]:
    """The face's messages for one frame (the body's ``rotations`` give the
    spine's share Chest carries, where the body sends Chest)."""
    q = eye_rotation(face.yaw, face.pitch)
    out = [prefix + _BONE.pack(*_unity(rest, q))
           for prefix, rest in zip(layout.eye_prefixes, layout.eye_rest, strict=True)]
    b = face.breath if math.isfinite(face.breath) else 0.0
    chest = _axis_quat(0, -CHEST_LIFT * b)
    spine, n = layout.chest_share
    if spine >= 0 and rotations is not None:
        chest = quat_multiply_one(share_one(tuple(rotations[spine]), n), chest)
    rots = (chest, _axis_quat(2, SHOULDER_LIFT * b), _axis_quat(2, -SHOULDER_LIFT * b))
    out += [prefix + _BONE.pack(*_unity(rest, r))
            for prefix, rest, r in zip(layout.breath_prefixes, layout.breath_rest, rots, strict=True)]
    for head, name in layout.blend:
        out.append(head + _VALUE.pack(_clip01(getattr(face, name)) if name else 0.0))
    for head, angle, sign in layout.look:
        out.append(head + _VALUE.pack(_clip01(sign * getattr(face, angle) / LOOK_FULL[angle])))
    return out


def _bundle_items(datagram: bytes) -> list[bytes]:
    items, i = [], len(BUNDLE_HEADER)
    while i < len(datagram):
        (n,) = struct.unpack_from(">i", datagram, i)
        items.append(datagram[i + 4:i + 4 + n])
        i += 4 + n
    return items


def with_face(datagrams: Sequence[bytes], messages: Sequence[bytes], bundled: bool = True,
              limit: int = DEFAULT_BUNDLE_LIMIT) -> list[bytes]:
    """A body frame's datagrams (ending with Blend/Apply, as live.output.vmc
    makes them) with the face's messages before the Apply; bundled, the
    Blend/Val messages and the Apply in one bundle."""
    out = list(datagrams)
    if not messages:
        return out
    if not bundled:
        if out and out[-1] == MSG_APPLY:
            out.pop()
        return out + list(messages) + [MSG_APPLY]
    last = out.pop() if out else BUNDLE_HEADER
    items = _bundle_items(last) if last.startswith(BUNDLE_HEADER) else [last]
    if items and items[-1] == MSG_APPLY:
        items.pop()
    vals = [m for m in messages if m.startswith(_VAL_HEAD)]
    bones = [m for m in messages if not m.startswith(_VAL_HEAD)]
    tail = vals + [MSG_APPLY]
    tail_size = sum(4 + len(m) for m in tail)
    room = limit - len(BUNDLE_HEADER) - tail_size
    head = items + bones
    if sum(4 + len(m) for m in head) <= room:       # all of it in the body's last bundle
        return out + pack_bundles(head + tail, limit)
    return out + [d for d in pack_bundles(head, limit)] + _one_bundle(tail, limit)


_VAL_HEAD = osc_string(ADDR_VAL)


def _one_bundle(messages: list[bytes], limit: int) -> list[bytes]:
    """Blend/Vals and the Apply in one bundle (beyond ``limit`` if it must:
    splitting them would let a receiver apply half a face)."""
    parts = [BUNDLE_HEADER]
    for m in messages:
        parts += [struct.pack(">i", len(m)), m]
    return [b"".join(parts)]
