"""Shared fixtures-as-functions for the motion tests: real pieces planned on
real rigs, and the solved pose's joint positions via forward kinematics."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from live.body.contact import arm_penetration
from live.body.ik import solve_pose
from live.body.rig import Rig, forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.song import Song, load_song
from live.motion.keyframes import Kind
from live.motion.motion_plan import MotionPlan
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.segmentation.dp import Segment, segment_notes
from live.segmentation.objective import SegmentParams

MIDI = Path(__file__).resolve().parent.parent / "data" / "midi" / "permissive"
PIECES = {
    "demo": "demo",                                                   # Bach, Air (BWV 1068)
    "folk": str(MIDI / "folk_english_william_and_nancy_magenta.mid"),  # melody + accompaniment
    "reel": str(MIDI / "folk_reel_sally_gardens_cre.mid"),            # fast, beats from the metre
    "drums": str(MIDI / "rock_multitrack_with_drums_magenta.mid"),    # band with drums on ch 10
}
RIGS = ("adult", "child", "tall")
HIGH_FPS = 240.0         # sampled finely enough to see a beat's stop
VIEW_FPS = 60.0          # what a viewer sees
DEPTH_LIMIT = 0.01       # metres: the deepest overlap of an arm with the body allowed anywhere
MAX_UPPER_ARM_DEG = 8.0  # an upper arm's turn per 60 fps frame (480 deg/s)


@dataclass(frozen=True)
class Planned:
    song: Song
    segments: tuple[Segment, ...]
    rig: Rig
    params: MotionParams
    plan: MotionPlan

    def fk(self, times) -> tuple[np.ndarray, np.ndarray]:
        """FK joint positions (n, joints, 3) and world rotations of the solved pose."""
        pose = solve_pose(self.rig, self.plan.sample_many(np.asarray(times, dtype=float)))
        out = forward_kinematics(self.rig, pose)
        return out.positions, out.rotations

    def joint(self, times, name: str) -> np.ndarray:
        return self.fk(times)[0][:, self.rig.index(name)]

    def pose(self, times):
        return solve_pose(self.rig, self.plan.sample_many(np.asarray(times, dtype=float)))


@cache
def config() -> dict:
    return load_config()


@cache
def song(piece: str) -> tuple[Song, tuple[Segment, ...]]:
    s = load_song(PIECES[piece], config=config())
    params = SegmentParams.from_config(config()).for_notes(s.notes)
    return s, segment_notes(s.notes, params)


# The left hand's own gestures alone (long notes, staccato): no joining the
# right in loud climaxes, no phrase-end marks (tests/test_expression.py has those).
LEFT_OWN = (("left_join_level", 1.01), ("left_mark_level", 1.01), ("left_rest_level", 0.0))


@cache
def planned(piece: str, rig_name: str = "adult", preset: str | None = None,
            overrides: tuple[tuple[str, float], ...] = ()) -> Planned:
    s, segs = song(piece)
    rig = load_rig(rig_name)
    params = MotionParams.from_config(config(), preset).with_overrides(**dict(overrides))
    return Planned(s, segs, rig, params, plan_song(segs, rig, params))


def speeds(points: np.ndarray, dt: float) -> np.ndarray:
    return np.linalg.norm(np.diff(points, axis=0), axis=-1) / dt


def worst_depth(piece, rig, preset):
    p = planned(piece, rig, preset)
    times = np.arange(0.0, p.song.duration_s + 1.0, 1.0 / 60.0)
    pos, rot = p.fk(times)
    return arm_penetration(p.rig, pos, rot)


def wrist_path(P, fps):
    t = np.arange(0.0, P.song.duration_s + 0.5, 1.0 / fps)
    return t, P.joint(t, "r_wrist")


def beat_times(P):
    return np.array([t for sp in P.plan.plans
                     for t, k in zip(sp.keyframes.times, sp.keyframes.kinds, strict=True)
                     if k == Kind.BEAT])


def speed_along(P):
    t = np.arange(P.song.notes[0].onset_s, P.song.notes[-1].end_s, 1.0 / HIGH_FPS)
    return t, np.linalg.norm(np.diff(P.plan.world_right(t), axis=0), axis=-1) * HIGH_FPS


def stop_hardness(P) -> float:
    """Median over beats of the speed 20 ms before the beat over the peak of
    the 300 ms before it: near 1 the hand arrives at full speed and stops
    dead, low it brakes gently."""
    t, v = speed_along(P)
    out = []
    for sp in P.plan.plans:
        for tb, kind in zip(sp.keyframes.times, sp.keyframes.kinds, strict=True):
            i = int(np.searchsorted(t, tb))
            if kind != Kind.BEAT or i < 80:
                continue
            peak = v[i - 72:i].max()
            if peak > 0.05:
                out.append(v[i - 5] / peak)
    return float(np.median(out))


def nod_and_sway_deg(P) -> tuple[float, float]:
    t = np.arange(0.0, P.song.duration_s, 1.0 / 60.0)
    tg = P.plan.sample_many(t)
    return (float(np.percentile(np.degrees(tg.head[:, 0]), 99)),
            float(np.percentile(np.abs(np.degrees(tg.torso[:, 2])), 99)))
