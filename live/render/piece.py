"""One song rendered the way ``live-motion render`` renders it, and the texts
it writes: the BVH and the JSON trace. ``render`` (one file) and ``batch``
(a corpus) both go through ``render_piece``, so a file's outputs are the same
bytes whichever command made them.

No I/O: the commands write what these return.
"""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from live.body.rig import Rig
from live.midi.song import Song
from live.motion.motion_plan import MotionPlan, SegmentPlan
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.render.beat_alignment import BeatAlignment, beat_alignment
from live.render.bvh import bvh_text
from live.render.offline import Rendered, frame_times, plan_faces, render_plan, trace
from live.segmentation.dp import Segment, segment_notes
from live.segmentation.objective import SegmentParams
from live.segmentation.report import segment_report


@dataclass(frozen=True, slots=True)
class Piece:
    song: Song
    rig: Rig
    params: MotionParams
    fps: float
    seg_params: SegmentParams
    segments: tuple[Segment, ...]
    plan: MotionPlan
    rendered: Rendered
    alignment: BeatAlignment

    @property
    def frames(self) -> int:
        return len(self.rendered.times)


def render_piece(song: Song, rig: Rig, params: MotionParams, seg_params: SegmentParams,
                 fps: float, progress: Callable[[int, int], None] | None = None) -> Piece:
    """Segment, plan and render ``song`` at ``fps``; ``seg_params`` are the
    config's (fitted to the song's notes here)."""
    fitted = seg_params.for_notes(song.notes)
    segments = tuple(segment_notes(song.notes, fitted))
    plan = plan_song(segments, rig, params)
    rendered = render_plan(plan, rig, frame_times(song.duration_s, fps), progress)
    alignment = beat_alignment(rendered.positions, fps,
                               [n.onset_s for n in song.notes if n.is_beat])
    return Piece(song, rig, params, fps, fitted, segments, plan, rendered, alignment)


def piece_faces(piece: Piece) -> np.ndarray:
    """(F, 7) the face at each rendered frame (``plan_faces``): what the video draws."""
    return plan_faces(piece.plan, piece.segments, piece.rig, piece.rendered.times,
                      piece.params.variation_seed)


def sweep_record(plan: SegmentPlan) -> dict[str, Any]:
    """A segment's sweep in the JSON trace; under ``--preset auto`` with what
    the style heard and chose (``style``: energy, swing, the anchors' weights,
    the values laid over the params)."""
    out: dict[str, Any] = {"segment": plan.index, "start_s": round(plan.start_s, 6),
                           "end_s": round(plan.end_s, 6), "direction": plan.direction,
                           "y_factor": round(plan.y_factor, 6)}
    if plan.style is not None:
        out["style"] = plan.style.as_json()
    return out


def piece_bvh(piece: Piece) -> str:
    return bvh_text(piece.rig, piece.rendered.pose, piece.fps)


def piece_json(piece: Piece) -> str:
    """The JSON trace: the segmentation, per-frame wrist and head positions,
    the keyframes, the sweeps and the beat alignment."""
    doc = segment_report(piece.song, piece.segments, piece.seg_params)
    doc.update({
        "fps": piece.fps,
        "frames": piece.frames,
        "rig": piece.rig.name,
        "preset": piece.params.preset,
        "motion": piece.params.as_json(),
        "sweeps": [sweep_record(p) for p in piece.plan.plans],
        "keyframes": piece.plan.keyframes(),
        "followed": [f.as_json() for f in piece.song.followed],   # who led while the melody rested
        "beat_alignment": piece.alignment.as_json(),
    })
    doc.update(trace(piece.rendered, piece.rig))
    return json.dumps(doc, separators=(",", ":")) + "\n"
