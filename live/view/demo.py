"""A stand-in motion for the view: a conductor-like swing of the right arm,
a slower left arm, a nod on the beat. Pure functions of time; used by the
view benchmark, the tests' fake pipeline, and when no planner is around.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, Rig, rest_pose


def _about(axis: tuple[float, float, float], angle: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) of rotations by ``angle`` (...) about ``axis``."""
    rotvec = np.multiply.outer(np.asarray(angle, float), np.asarray(axis, float))
    return Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(rotvec.shape[:-1] + (4,))


def _then(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation ``a * b`` (apply b, then a) of quaternion arrays."""
    shape = np.broadcast_shapes(a.shape, b.shape)
    ra = Rotation.from_quat(np.broadcast_to(a, shape).reshape(-1, 4))
    rb = Rotation.from_quat(np.broadcast_to(b, shape).reshape(-1, 4))
    return (ra * rb).as_quat().reshape(shape)


def raised_arm_pose(rig: Rig, degrees: float = 80.0) -> Pose:
    """The T-pose with the right upper arm lifted ``degrees`` towards vertical."""
    pose = rest_pose(rig)
    rot = pose.rotations.copy()
    # The right arm points along -X; a negative turn about +Z lifts it up.
    rot[rig.index("r_shoulder")] = _about((0, 0, 1), np.array(math.radians(-degrees)))
    return Pose(pose.root_position, rot)


def swing_poses(rig: Rig, times: np.ndarray, bpm: float = 96.0) -> Pose:
    """Poses (len(times),) of a swing that sweeps once per bar and dips on each beat."""
    t = np.asarray(times, dtype=float)
    beat = t * bpm / 60.0
    phase = 2 * math.pi * beat / 4.0                 # one sweep per 4/4 bar
    dip = np.abs(np.sin(math.pi * beat)) ** 0.6        # drops to 0 on every beat
    pose = rest_pose(rig, t.shape)
    rot = pose.rotations.copy()
    lift = -(0.45 + 0.35 * dip + 0.2 * np.sin(phase))          # right arm up and down
    forward = 0.6 + 0.45 * np.sin(phase)                        # and across the front
    rot[:, rig.index("r_shoulder")] = _then(_about((0, 1, 0), forward),
                                                    _about((0, 0, 1), lift))
    rot[:, rig.index("r_elbow")] = _about((0, 1, 0), 0.5 + 0.3 * np.cos(phase))
    rot[:, rig.index("l_shoulder")] = _then(_about((0, 1, 0), -0.5 - 0.1 * np.sin(phase / 2)),
                                                    _about((0, 0, 1), -0.9 + 0.15 * np.sin(phase / 2)))
    rot[:, rig.index("l_elbow")] = _about((0, 1, 0), -0.6 + 0.0 * t)
    rot[:, rig.index("skullbase")] = _about((1, 0, 0), 0.12 * (1 - dip))
    rot[:, rig.index("vl5")] = _about((0, 1, 0), 0.08 * np.sin(phase))
    return Pose(pose.root_position, rot)


def beat_times(duration_s: float, bpm: float = 96.0) -> np.ndarray:
    return np.arange(0.0, duration_s, 60.0 / bpm)


def bar_times(duration_s: float, bpm: float = 96.0) -> np.ndarray:
    return np.arange(0.0, duration_s, 4 * 60.0 / bpm)
