"""Right-hand keyframes of one segment (paper eq. 7-8 as docs/DESIGN.md §4.2 reads them).

``x_k = x_start + dir * (t_k / T_seg) * x_scale``: time runs across the sweep,
``dir`` alternating per segment so the hand goes back and forth without
resetting; ``y_k = y_mid + (pitch_k - median pitch) * y_scale``: the segment's
median pitch sits at mid height. A rest keeps the height before it, dipped a
little. Then Figure 8, lines 4-7: if a keyframe leaves the reach sphere, the
segment's heights are rescaled toward mid height, never clipped.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from live.midi.notes import Note
from live.motion.ornaments import fold_heights
from live.motion.reach import BodyFrame, fit_factor, reach_ratio, scale_y


class Kind(IntEnum):
    REGULAR = 0
    BEAT = 1
    REST = 2


KIND_NAMES = {Kind.REGULAR: "regular", Kind.BEAT: "beat", Kind.REST: "rest"}


def note_kind(note: Note) -> Kind:
    return Kind.REST if note.is_rest else (Kind.BEAT if note.is_beat else Kind.REGULAR)


@dataclass(frozen=True, slots=True)
class Keyframes:
    """One keyframe per note of a segment, at its onset, plus the segment's end."""

    times: np.ndarray          # (m,) onsets, seconds
    points: np.ndarray         # (m, 3) wrist positions, rest character frame
    kinds: np.ndarray          # (m,) Kind
    intensity: np.ndarray      # (m,) 0-120
    end_time: float            # the segment's end
    end_point: np.ndarray      # (3,) where the sweep ends (x_start + dir * x_scale)
    y_factor: float            # the Figure 8 rescale applied (1: none)
    moved: int = 0             # keyframes the contact check moved forward, off the torso

    def __len__(self) -> int:
        return len(self.times)


def raw_heights(notes: tuple[Note, ...], frame: BodyFrame, y_scale_m: float,
                rest_dip_m: float) -> np.ndarray:
    """Eq. 8 per note; rests take the height before them, minus a dip."""
    pitched = [n.pitch for n in notes if n.pitch is not None]
    median = float(np.median(pitched)) if pitched else 0.0
    heights = np.empty(len(notes))
    prev = frame.y_mid
    for k, note in enumerate(notes):
        if note.pitch is None:
            heights[k] = prev - rest_dip_m
        else:
            heights[k] = frame.y_mid + (note.pitch - median) * y_scale_m
            prev = heights[k]
    return heights


def plan_keyframes(notes: tuple[Note, ...], start_s: float, end_s: float, direction: int,
                   frame: BodyFrame, y_scale: float, rest_dip: float,
                   grace_s: float = 0.0) -> Keyframes:
    """Keyframes of a segment's notes (``y_scale``, ``rest_dip`` in arm lengths;
    notes closer than ``grace_s`` to the next are folded, live/motion/ornaments.py)."""
    span = max(end_s - start_s, 1e-3)
    onsets = np.array([n.onset_s for n in notes], dtype=float)
    share = np.clip((onsets - start_s) / span, 0.0, 1.0)
    x0 = frame.sweep_start(direction)
    xs = x0 + direction * share * frame.x_scale
    ys = fold_heights(raw_heights(notes, frame, y_scale * frame.arm, rest_dip * frame.arm),
                      notes, grace_s)
    points = np.column_stack([xs, ys, frame.depth_at(xs)])
    last_y = ys[-1]
    x_end = x0 + direction * frame.x_scale
    end_point = np.array([x_end, last_y, float(frame.depth_at(x_end))])

    def inside(f: float) -> bool:
        pts = scale_y(np.vstack([points, end_point]), frame.y_mid, f)
        return bool(np.all(reach_ratio(pts, frame.shoulder, frame.radius) <= 1.0))

    factor = fit_factor(inside)
    pts = scale_y(points, frame.y_mid, factor)
    end_point = scale_y(end_point, frame.y_mid, factor)
    return Keyframes(
        times=onsets, points=pts,
        kinds=np.array([note_kind(n) for n in notes], dtype=int),
        intensity=np.array([n.intensity for n in notes], dtype=float),
        end_time=float(end_s), end_point=end_point, y_factor=factor,
        moved=int(np.count_nonzero(frame.moved(xs))))


def rescaled(kf: Keyframes, frame: BodyFrame, factor: float) -> Keyframes:
    """The keyframes with heights pulled further toward mid height (Figure 8,
    lines 12-14, when the trajectory between them leaves reach)."""
    return Keyframes(kf.times, scale_y(kf.points, frame.y_mid, factor), kf.kinds, kf.intensity,
                     kf.end_time, scale_y(kf.end_point, frame.y_mid, factor),
                     kf.y_factor * factor, kf.moved)


def narrowed(kf: Keyframes, frame: BodyFrame, amount: float,
             anchor_x: float | None = None) -> Keyframes:
    """The keyframes with the sweep narrowed by ``amount`` toward ``anchor_x``
    (default the sweep's centre; the hand's x when it arrives from the last
    sweep, so a smaller gesture starts where the hand is and its lead-in does
    not cross the sweep), x order, hence time order across it, kept, back on
    the working surface."""
    centre = frame.x_centre if anchor_x is None else anchor_x

    def narrow(p: np.ndarray) -> np.ndarray:
        out = np.array(p, dtype=float)
        out[..., 0] = centre + amount * (out[..., 0] - centre)
        out[..., 2] = frame.depth_at(out[..., 0])
        return out
    return Keyframes(kf.times, narrow(kf.points), kf.kinds, kf.intensity, kf.end_time,
                     narrow(kf.end_point), kf.y_factor, kf.moved)
