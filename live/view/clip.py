"""Snapshots of a rendered clip: what the live view would have shown at each
frame of a stack of poses (video export, benchmarks, the README frame).

Offline the whole motion is known, so the right wrist's trail is its own
past and its planned path is its own future up to the end of the next
segment, both by forward kinematics of the poses themselves.
"""
from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from live.body.rig import Pose, Rig, forward_kinematics
from live.motion.face import Face
from live.view.state import Param, ViewState


def wrist_track(rig: Rig, poses: Pose) -> np.ndarray:
    """(F, 3) right wrist positions of a pose stack."""
    return forward_kinematics(rig, poses).positions[..., rig.index("r_wrist"), :]


def clip_states(rig: Rig, poses: Pose, fps: float, *, start_s: float = 0.0,
                boundaries_s: Sequence[float] | npt.NDArray[np.float64] = (),
                beats_s: Sequence[float] | npt.NDArray[np.float64] = (),
                trail_s: float = 1.5, tempo_bpm: float | None = None,
                params: Sequence[Param] = (), hud: Mapping[str, str] | None = None,
                faces: npt.NDArray[np.float64] | None = None) -> Iterator[ViewState]:
    """One ViewState per frame; frame i shows time ``start_s + i / fps``.

    ``boundaries_s``: segment start times (sorted); the path runs to the end
    of the segment after the current one (or ``trail_s`` ahead without
    segments). ``beats_s``: beat onset times (sorted). ``faces``: (F, 7) the
    face of each frame (live/render/offline.py ``plan_faces``), None: neutral."""
    frames = len(poses)
    track = wrist_track(rig, poses).astype(np.float32)
    times = start_s + np.arange(frames) / fps
    bounds = np.asarray(sorted(boundaries_s), dtype=float)
    beats = np.asarray(sorted(beats_s), dtype=float)
    trail_n = max(2, int(round(trail_s * fps)))

    def frame_at(t: float) -> int:
        return int(np.clip(np.round((t - start_s) * fps), 0, frames - 1))

    for i, t in enumerate(times):
        if len(bounds):
            k = int(np.searchsorted(bounds, t, side="right"))   # bounds[k] is the next start
            path_end = frame_at(bounds[k + 1]) if k + 1 < len(bounds) else frames - 1
            ahead = bounds[k:k + 2]
            marks = track[[frame_at(b) for b in ahead]]   # (0, 3) when none is ahead
            segment = k if k > 0 else None
        else:
            path_end = min(frames - 1, i + trail_n)
            marks, segment = track[:0], None
            k = 0
        b = int(np.searchsorted(beats, t, side="right"))
        yield ViewState(
            rig=rig, pose=poses.frame(i), time_s=float(t),
            face=None if faces is None else Face(*(float(v) for v in faces[i])),
            trail=track[max(0, i - trail_n):i + 1],
            path=track[i:path_end + 1],
            boundaries=marks,
            last_beat_s=float(beats[b - 1]) if b > 0 else None,
            tempo_bpm=tempo_bpm, segment=segment,
            params=tuple(params), hud=hud or {}, seq=i)
