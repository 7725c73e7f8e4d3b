"""Offline rendering: a song's segments planned, sampled at every frame, solved
onto a rig (the same plan, IK and FK the live daemon runs, all frames at once).

No I/O: ``live.commands.render`` writes the results, ``live.bench.render``
times them.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from live.body.contact import arm_penetration
from live.body.ik import elbow_turns, solve_pose
from live.body.rig import Pose, Rig, forward_kinematics
from live.motion.face import eye_point, face_many, track_of
from live.motion.layers import with_limbs
from live.motion.motion_plan import MotionPlan
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.segmentation.dp import Segment

CHUNK = 4096                # frames per IK batch: bounded memory, and a progress tick


@dataclass(frozen=True, slots=True)
class Rendered:
    times: np.ndarray          # (frames,) seconds
    plan: MotionPlan
    pose: Pose                 # (frames, n) local rotations, root
    positions: np.ndarray      # (frames, n, 3) FK joint positions, character frame
    head_top: np.ndarray       # (frames, 3) the head's end site (shows nods)


def frame_count(duration_s: float, fps: float) -> int:
    """Frames in a clip of ``duration_s`` at ``fps`` (at least one)."""
    return max(1, int(round(duration_s * fps)))


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    return np.arange(frame_count(duration_s, fps)) / float(fps)


def render_plan(plan: MotionPlan, rig: Rig, times: np.ndarray,
                progress: Callable[[int, int], None] | None = None) -> Rendered:
    """Sample, solve, lay the fingers and legs on (live/motion/layers.py) and
    run FK for every time, in chunks of CHUNK frames."""
    times = np.asarray(times, dtype=float)
    n = len(times)
    rot = np.empty((n, len(rig), 4))
    root = np.empty((n, 3))
    pos = np.empty((n, len(rig), 3))
    top = np.empty((n, 3))
    head = rig.index("skullbase")
    tip = np.asarray(rig.end_sites[head] or (0.0, 0.0, 0.0), dtype=float)
    for a in range(0, n, CHUNK):
        b = min(n, a + CHUNK)
        targets = plan.sample_many(times[a:b])
        pose = with_limbs(rig, plan, times[a:b], solve_pose(rig, targets), targets.head[:, 0])
        fk = forward_kinematics(rig, pose)
        rot[a:b], root[a:b], pos[a:b] = pose.rotations, pose.root_position, fk.positions
        top[a:b] = fk.positions[:, head] + Rotation.from_quat(fk.rotations[:, head]).apply(tip)
        if progress is not None:
            progress(b, n)
    return Rendered(times, plan, Pose(root, rot), pos, top)


def plan_faces(plan: MotionPlan, segments: Sequence[Segment], rig: Rig, times: np.ndarray,
               seed: int) -> np.ndarray:
    """(F, 7) the face at each time (live/motion/face.py ``FIELDS``), as a live
    performer's ``face_at`` gives it: the track of the planned segments, the
    leading hand the eyes glance at, the plan's stillness and idle. ``seed``:
    motion.variation_seed, as live."""
    track = track_of(segments, plan.plans, seed)
    return face_many(track, times, lambda t: plan.sample_rows(t)[0], eye_point(rig),
                     plan.still(), plan.idle[0])


def render_song(segments: Sequence[Segment], rig: Rig, params: MotionParams,
                duration_s: float, fps: float,
                progress: Callable[[int, int], None] | None = None) -> Rendered:
    plan = plan_song(segments, rig, params)
    return render_plan(plan, rig, frame_times(duration_s, fps), progress)


def trace(rendered: Rendered, rig: Rig, decimals: int = 5) -> dict[str, Any]:
    """Per-frame wrist and head positions, as lists for JSON."""
    def rows(a: np.ndarray) -> list[list[float]]:
        return np.round(a, decimals).tolist()
    return {
        "right_wrist": rows(rendered.positions[:, rig.index("r_wrist")]),
        "left_wrist": rows(rendered.positions[:, rig.index("l_wrist")]),
        "head": rows(rendered.head_top),
        "contact": contact_stats(rendered, rig),
    }


TURNED_RAD = np.radians(1.0)    # an elbow swivel this large counts as a moved elbow


def contact_stats(rendered: Rendered, rig: Rig) -> dict[str, Any]:
    """What the contact checks did: keyframes moved off the torso (planner),
    frames whose elbow the IK swung out, and the deepest overlap left (for
    reports only, so computed here rather than in every render)."""
    n = len(rendered.times)
    depth = np.empty(n)
    turn = np.empty((n, 2))
    for a in range(0, n, CHUNK):
        b = min(n, a + CHUNK)
        pose = Pose(rendered.pose.root_position[a:b], rendered.pose.rotations[a:b])
        fk = forward_kinematics(rig, pose)
        depth[a:b] = arm_penetration(rig, fk.positions, fk.rotations)
        turn[a:b] = elbow_turns(rig, rendered.plan.sample_many(rendered.times[a:b]))
    turned = np.abs(turn) > TURNED_RAD
    return {
        "moved_keyframes": int(sum(p.moved_targets for p in rendered.plan.plans)),
        "elbow_turned_frames": {"right": int(turned[:, 0].sum()), "left": int(turned[:, 1].sum())},
        "max_penetration_m": round(float(depth.max()), 5),
        "frames_penetrating_1cm": int((depth > 0.01).sum()),
    }
