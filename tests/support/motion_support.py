"""Shared fixtures-as-functions for the motion tests: real pieces planned on
real rigs, and the solved pose's joint positions via forward kinematics."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from live.body.ik import solve_pose
from live.body.rig import Rig, forward_kinematics, load_rig
from live.config.loader import load_config
from live.midi.song import Song, load_song
from live.motion.params import MotionParams
from live.motion.planner import MotionPlan, plan_song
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
