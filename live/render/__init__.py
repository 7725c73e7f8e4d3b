"""Offline output of a whole song: frames, BVH, the trajectory plot, video."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.render.beat_alignment import BODY_JOINTS, kinematic_beats, mean_joint_speed
    from live.render.bvh import bvh_text, write_bvh
    from live.render.npz import piece_npz
    from live.render.offline import frame_count, frame_times, render_plan
    from live.render.piece import Piece, piece_bvh, piece_faces, piece_json, render_piece
    from live.render.plot import plot_trajectories, require_matplotlib

__all__ = ["BODY_JOINTS", "bvh_text", "frame_count", "frame_times", "kinematic_beats",
           "mean_joint_speed", "Piece", "piece_bvh", "piece_faces", "piece_json", "piece_npz",
           "plot_trajectories", "render_piece", "render_plan", "require_matplotlib", "write_bvh"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
