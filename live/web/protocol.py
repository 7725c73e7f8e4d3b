"""What the daemon says to the page over the WebSocket; pure, no sockets.

On connecting, the page gets one text message, the show (JSON)::

    {"type": "hello", "version": 1, "fps": 60.0,
     "performers": [{"name": "solo", "vrm": "/avatar/0.vrm", "bones": ["Hips", ...]}]}

then one binary message a frame and performer, as the frame thread computes it::

    offset  0  u8    kind (1: a frame)
            1  u8    performer (its index in "performers")
            2  u16   rows (1 + its bones)
            4  u32   sequence number of this performer's frames (gaps: frames dropped)
            8  f64   t, seconds since the stream started (the VMC stream's /VMC/Ext/T)
           16  rows x 7 f32: px py pz qx qy qz qw
     then, when the frame has a face (live/motion/face.py), 6 f32:
                 blink joy fun sorrow (0..1), the eyes' yaw (+ the avatar's left) and
                 pitch (+ up) in degrees (the page sets three-vrm's lookAt by them)

all big-endian. The rows are the VMC stream's to the float
(``live.output.vmc.frame_bytes``): row 0 is Root/Pos (the root's displacement
from rest), then one row per bone of ``bones``, Unity axes, local rotations
relative to the T-pose. The page maps them onto three-vrm's normalized bones
as docs/RECEIVERS.md says for any VMC receiver, so the page, VSeeFace and the
test peer (tests/support/three_vrm) see one stream.

    Show.of(performers, fps).hello() -> str
    FrameEncoder(rig, index).encode(pose, t) -> bytes
    decode_frame(data) -> (index, seq, t, rows)        what the page does, for tests
    decode_face(data) -> (6,) array or None
"""
from __future__ import annotations

import json
import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from live.body.rig import Pose
from live.motion.face import Face
from live.output.vmc import VmcLayout, frame_bytes

VERSION = 1
KIND_FRAME = 1
HEADER = struct.Struct(">BBHId")
FACE = struct.Struct(">6f")
MAX_PERFORMERS = 255


@dataclass(frozen=True, slots=True)
class ShownPerformer:
    """One performer as the page draws it: its name, the URL of its avatar,
    the Unity bone names of its frames' rows after the root's."""

    name: str
    vrm: str
    bones: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Show:
    performers: tuple[ShownPerformer, ...]
    fps: float

    def hello(self) -> str:
        return json.dumps({"type": "hello", "version": VERSION, "fps": self.fps,
                           "performers": [{"name": p.name, "vrm": p.vrm, "bones": list(p.bones)}
                                          for p in self.performers]})


class FrameEncoder:
    """A performer's frames as binary messages; ``encode`` runs in the frame thread."""

    def __init__(self, rig: Any, index: int) -> None:
        if not 0 <= index < MAX_PERFORMERS:
            raise ValueError(f"performer index {index}: at most {MAX_PERFORMERS} performers")
        self.layout = VmcLayout.for_rig(rig)
        self.index = index
        self.rows = len(self.layout.bone_names) + 1
        self.seq = 0

    @property
    def bones(self) -> tuple[str, ...]:
        return self.layout.bone_names

    def encode(self, pose: Pose, t: float, face: Face | None = None) -> bytes:
        self.seq = (self.seq + 1) & 0xFFFFFFFF
        head = HEADER.pack(KIND_FRAME, self.index, self.rows, self.seq, float(t))
        body = head + frame_bytes(self.layout, pose.root_position, pose.rotations)
        if face is None:
            return body
        values = [face.blink, face.joy, face.fun, face.sorrow,
                  math.degrees(face.yaw), math.degrees(face.pitch)]
        return body + FACE.pack(*(v if math.isfinite(v) else 0.0 for v in values))


def decode_frame(data: bytes) -> tuple[int, int, float, np.ndarray]:
    """(performer, sequence number, t, (rows, 7) float array) of a frame message."""
    kind, index, rows, seq, t = HEADER.unpack_from(data)
    if kind != KIND_FRAME or len(data) not in (HEADER.size + rows * 28,
                                               HEADER.size + rows * 28 + FACE.size):
        raise ValueError(f"not a frame message ({len(data)} bytes, kind {kind})")
    values = np.frombuffer(data, dtype=">f4", offset=HEADER.size, count=rows * 7).reshape(rows, 7)
    return index, seq, t, values.astype(float)


def decode_face(data: bytes) -> np.ndarray | None:
    """A frame message's face (blink, joy, fun, sorrow, eyes' yaw and pitch), None if it has none."""
    rows = HEADER.unpack_from(data)[2]
    at = HEADER.size + rows * 28
    return np.array(FACE.unpack_from(data, at)) if len(data) == at + FACE.size else None


def shown(names: Sequence[str], vrms: Sequence[str], encoders: Sequence[FrameEncoder],
          fps: float) -> Show:
    return Show(tuple(ShownPerformer(n, v, e.bones)
                      for n, v, e in zip(names, vrms, encoders, strict=True)), float(fps))
