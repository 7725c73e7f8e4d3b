"""The plain OSC scheme for VJ tools (TouchDesigner, Resolume, Max); pure, no sockets.

Everything sits under one prefix (default ``/live``); joint names are the
rig's H-Anim names (``r_elbow``), axes the character frame (H-Anim: +Y up,
+Z front, +X the character's left, metres). Per frame::

    /live/root x y z                      (f f f)   HumanoidRoot position
    /live/joint/NAME qx qy qz qw           (f x4)    local rotation, T-pose relative    rotation: quat|both
    /live/euler/NAME x y z                 (f x3)    the same in degrees, BVH order:   rotation: euler|both
                                                     R = Rz(z) Rx(x) Ry(y), each in [-180, 180]
    /live/pos/NAME x y z                   (f x3)    joint position, when given (e.g. the wrists)
    /live/face blink joy fun sorrow yaw pitch breath   (f x7)  the face (live/motion/face.py), after
                                                     the joints, its own datagram: eyelids 0 open
                                                     .. 1 shut, expressions 0..1, the eyes' yaw
                                                     (+ the avatar's left) and pitch (+ up) in
                                                     degrees, the chest's breath 0 out .. ~1 in

Musical events, sent when they happen (the daemon sends them delayed by the
look-ahead, in step with the avatar)::

    /live/note pitch velocity duration_s   (i i f)
    /live/beat count                       (i)       a running beat counter: a change is a trigger
    /live/segment index n_notes duration_s (i i f)   a new segment starts
    /live/tempo bpm                        (f)

Why this shape: TouchDesigner's OSC In CHOP turns each address into channels
(``live/euler/r_elbow1..3``), Resolume and Max route by address, and a VJ maps
degrees to a knob more readily than a quaternion, so ``both`` is the default.
Every float is float32. ``bundle=False`` (default) sends plain messages, which
every tool accepts; ``bundle=True`` packs a frame into bundles under
``bundle_limit`` bytes.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np

from live.body.rotations import quat_to_euler_zxy
from live.output.osc import (
    DEFAULT_BUNDLE_LIMIT,
    FixedPacking,
    osc_message,
    osc_string,
    pack_bundles,
)
from live.output.sink import BeatCue, Cue, NoteCue, SegmentCue, TempoCue

ROTATION_MODES = ("quat", "euler", "both")
_FACE = struct.Struct(">7f")


class PlainOscEncoder:
    """Datagrams of the plain scheme for one rig's joint names."""

    def __init__(
        self,
        joints: Sequence[str],
        prefix: str = "/live",
        rotation: str = "both",
        bundle: bool = False,
        bundle_limit: int = DEFAULT_BUNDLE_LIMIT,
    ) -> None:
        if rotation not in ROTATION_MODES:
            raise ValueError(f"rotation must be one of {', '.join(ROTATION_MODES)}")
        if not prefix.startswith("/") or prefix.endswith("/") or any(c in prefix for c in " #*,?[]{}"):
            raise ValueError(f"OSC prefix must start with '/', not end with one, and hold no spaces "
                             f"or pattern characters: {prefix!r}")
        self.joints = tuple(joints)
        self.prefix = prefix
        self.rotation = rotation
        self.bundle = bundle
        self.bundle_limit = bundle_limit
        self._quat_prefixes = [osc_string(f"{prefix}/joint/{j}") + osc_string(",ffff") for j in self.joints]
        self._euler_prefixes = [osc_string(f"{prefix}/euler/{j}") + osc_string(",fff") for j in self.joints]
        self._root_prefix = osc_string(f"{prefix}/root") + osc_string(",fff")
        self._face_prefix = osc_string(f"{prefix}/face") + osc_string(",fffffff")
        self._pos_prefixes: dict[str, bytes] = {}
        self._addr = {kind: f"{prefix}/{kind}" for kind in ("note", "beat", "segment", "tempo")}
        # a frame with no positions: its packing worked out once (the same bytes)
        heads = [self._root_prefix]
        tails = [12]
        if rotation in ("quat", "both"):
            heads += self._quat_prefixes
            tails += [16] * len(self.joints)
        if rotation in ("euler", "both"):
            heads += self._euler_prefixes
            tails += [12] * len(self.joints)
        self._packing = FixedPacking(heads, tails, bundle, bundle_limit)

    def encode_face(self, face: Any) -> bytes:
        """The face's one message (``/live/face``, seven floats)."""
        values = [float(face.blink), float(face.joy), float(face.fun), float(face.sorrow),
                  math.degrees(face.yaw), math.degrees(face.pitch), float(face.breath)]
        return self._face_prefix + _FACE.pack(*(v if math.isfinite(v) else 0.0 for v in values))

    def encode_pose(self, pose: Any, positions: dict[str, Any] | None = None) -> list[bytes]:
        """One frame: root, rotations (quat and/or Euler), optional positions by joint name."""
        rot = np.asarray(pose.rotations, dtype=float)
        if rot.shape != (len(self.joints), 4):
            raise ValueError(f"one frame's rotations must be ({len(self.joints)}, 4), got {rot.shape}")
        if not math.isfinite(np.add.reduce(np.abs(rot), axis=None)):   # (as in live.output.vmc)
            rot = np.where(np.isfinite(rot).all(axis=1, keepdims=True), rot, (0.0, 0.0, 0.0, 1.0))
        root = np.asarray(pose.root_position, dtype=float)
        raw = [np.nan_to_num(root).astype(">f4").tobytes()]
        if self.rotation in ("quat", "both"):
            raw.append(rot.astype(">f4").tobytes())
        if self.rotation in ("euler", "both"):
            raw.append(quat_to_euler_zxy(rot).astype(">f4").tobytes())
        if not positions and root.size == 3:
            return self._packing.pack(b"".join(raw))
        messages = [self._root_prefix + raw[0]]
        if self.rotation in ("quat", "both"):
            messages += [p + raw[1][16 * i:16 * i + 16] for i, p in enumerate(self._quat_prefixes)]
        if self.rotation in ("euler", "both"):
            raw_euler = raw[-1]
            messages += [p + raw_euler[12 * i:12 * i + 12] for i, p in enumerate(self._euler_prefixes)]
        for name, value in (positions or {}).items():
            prefix = self._pos_prefixes.get(name)
            if prefix is None:
                prefix = self._pos_prefixes[name] = osc_string(f"{self.prefix}/pos/{name}") + osc_string(",fff")
            messages.append(prefix + np.nan_to_num(np.asarray(value, dtype=float)).astype(">f4").tobytes())
        return pack_bundles(messages, self.bundle_limit) if self.bundle else messages

    def encode_cue(self, cue: Cue) -> bytes | None:
        """The datagram of a musical cue; None for one the scheme has no address for."""
        match cue:
            case NoteCue():
                return self.note(cue.pitch, cue.velocity, cue.duration_s)
            case BeatCue():
                return self.beat(cue.count)
            case SegmentCue():
                return self.segment(cue.index, cue.n_notes, cue.duration_s)
            case TempoCue():
                return self.tempo(cue.bpm)
        return None

    def note(self, pitch: int, velocity: int, duration_s: float) -> bytes:
        return osc_message(self._addr["note"], int(pitch), int(velocity), _finite(duration_s))

    def beat(self, count: int) -> bytes:
        return osc_message(self._addr["beat"], int(count))

    def segment(self, index: int, n_notes: int, duration_s: float) -> bytes:
        return osc_message(self._addr["segment"], int(index), int(n_notes), _finite(duration_s))

    def tempo(self, bpm: float) -> bytes:
        return osc_message(self._addr["tempo"], _finite(bpm))


def _finite(value: float) -> float:
    value = float(value)
    return value if math.isfinite(value) else 0.0


__all__ = ["ROTATION_MODES", "PlainOscEncoder"]
