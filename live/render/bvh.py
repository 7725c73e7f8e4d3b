"""BVH output (docs/DESIGN.md §6.3): a rig's LOA1 hierarchy and a clip of poses.

Metres, +Y up, the rig's offsets; the root has ``Xposition Yposition
Zposition Zrotation Xrotation Yrotation``, every other joint ``Zrotation
Xrotation Yrotation``, in degrees; leaves end in an ``End Site`` (the rig's
tip). The root's OFFSET is zero and its position channels are absolute:
tools that add the OFFSET to the channels and tools that take the channels
as the position (Blender, three.js) then agree.

BVH's ZXY means R = Rz * Rx * Ry on column vectors (rotate about Z, then the
new X, then the new Y): scipy's intrinsic ``as_euler('ZXY')``, whose angles
come out in that channel order.
"""
from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

import numpy as np
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, Rig
from live.render.decimal_text import rows_text

ROOT_CHANNELS = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
JOINT_CHANNELS = "CHANNELS 3 Zrotation Xrotation Yrotation"
_POS_DECIMALS = 6   # micrometres
_ROT_DECIMALS = 5   # 1e-5 degree: under a micrometre of wrist error on a 2 m chain


def _offset(v: np.ndarray | tuple[float, float, float]) -> str:
    x, y, z = (float(c) + 0.0 for c in v)   # + 0.0 turns -0.0 into 0.0
    return f"OFFSET {x:.6f} {y:.6f} {z:.6f}"


def depth_first(rig: Rig) -> list[int]:
    """Joint indices in the order BVH lists them (and its channels run)."""
    order: list[int] = []

    def visit(j: int) -> None:
        order.append(j)
        for child in rig.children(j):
            visit(child)
    visit(0)
    return order


def hierarchy(rig: Rig) -> str:
    """The HIERARCHY section for ``rig``."""
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> Iterator[str]:
        pad = "\t" * depth
        yield f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {rig.joints[j]}"
        yield f"{pad}{{"
        yield f"{pad}\t{_offset(rig.offsets[j] if depth else (0.0, 0.0, 0.0))}"
        yield f"{pad}\t{ROOT_CHANNELS if depth == 0 else JOINT_CHANNELS}"
        children = rig.children(j)
        for child in children:
            yield from emit(child, depth + 1)
        if not children:
            tip = rig.end_sites[j] or (0.0, 0.0, 0.0)
            yield f"{pad}\tEnd Site"
            yield f"{pad}\t{{"
            yield f"{pad}\t\t{_offset(tip)}"
            yield f"{pad}\t}}"
        yield f"{pad}}}"
    lines.extend(emit(0, 0))
    return "\n".join(lines) + "\n"


def motion_table(rig: Rig, frames: Pose) -> np.ndarray:
    """Channel values (frames, 3 + 3 n): root position (m), then per joint in
    depth-first order its Z, X, Y Euler angles in degrees."""
    rot = np.asarray(frames.rotations, dtype=float)
    root = np.asarray(frames.root_position, dtype=float)
    if rot.ndim == 2:                       # a single pose is a one-frame clip
        rot, root = rot[None], root[None]
    if rot.ndim != 3 or rot.shape[1:] != (len(rig), 4):
        raise ValueError(f"BVH frames want rotations (frames, {len(rig)}, 4), got {rot.shape}")
    count = rot.shape[0]
    order = depth_first(rig)
    table = np.empty((count, 3 + 3 * len(rig)))
    table[:, :3] = root
    if count:
        with warnings.catch_warnings():
            # At X = +-90 degrees Z and Y share an axis; scipy warns and still
            # returns angles that compose to the same rotation.
            warnings.simplefilter("ignore", UserWarning)
            euler = Rotation.from_quat(rot[:, order].reshape(-1, 4)).as_euler("ZXY", degrees=True)
        table[:, 3:] = euler.reshape(count, -1)
    return table


def bvh_text(rig: Rig, frames: Pose, fps: float) -> str:
    """The whole BVH file as a string."""
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    table = motion_table(rig, frames)
    count, width = table.shape
    # The same text as one % over the values rounded (docs/DESIGN.md §6.3),
    # several times faster: live/render/decimal_text.py.
    body = rows_text(table, [_POS_DECIMALS] * 3 + [_ROT_DECIMALS] * (width - 3))
    head = f"MOTION\nFrames: {count}\nFrame Time: {1.0 / fps:.10g}\n"
    return hierarchy(rig) + head + body


def write_bvh(file_or_path: str | Path | TextIO, rig: Rig, pose_frames: Pose, fps: float) -> None:
    """Write ``pose_frames`` (a Pose with a leading frame dim) as BVH at ``fps``."""
    text = bvh_text(rig, pose_frames, fps)
    if hasattr(file_or_path, "write"):
        file_or_path.write(text)
        return
    with open(file_or_path, "w", encoding="ascii", newline="\n") as out:
        out.write(text)
