"""The Beat Alignment Score: do the body's kinematic beats fall on the music's
beats (docs/MOTION.md "Still on the beat")?

As Bailando (Siyao et al., CVPR 2022) and EDGE (Tseng et al., CVPR 2023)
define it: the body's *kinematic beats* are the local minima of its mean joint
speed (every joint's frame-to-frame displacement, averaged over joints, then
smoothed by a Gaussian of 5 frames at 60 fps); each music beat scores
``exp(-d^2 / (2 sigma^2))``, ``d`` its distance to the nearest kinematic beat,
``sigma`` 3 frames at 60 fps; the score is the mean over the music beats.

The joints are the body's: a rig's first 18, H-Anim LOA1's (live/body/rig.py
puts them first). LOA2's 30 finger joints after them are left out, as
SMPL's 24 joints, over which Bailando and EDGE score, have no fingers: they
ride the wrists, and counted they would weigh the hands 32 joints in 48.

Pure: joint positions and beat times in, numbers out. Other frame rates keep
the same widths in seconds. A speed sample is the step between two frames, so
it is placed half way between them.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

from live.body.rig import LOA1_JOINTS

REFERENCE_FPS = 60.0
BODY_JOINTS = len(LOA1_JOINTS)   # the joints scored: LOA1's, first in every rig
SMOOTH_FRAMES = 5.0      # Bailando's gaussian_filter(kinetic_vel, 5), at 60 fps
SIGMA_FRAMES = 3.0       # the score's width: exp(-d^2 / 2 / 9) in frames at 60 fps


@dataclass(frozen=True, slots=True)
class BeatAlignment:
    """``score``: the mean over music beats (Bailando's, EDGE's); ``precision``:
    the same kernel averaged over kinematic beats instead (AIST++'s form, which
    also marks down minima that fall between beats). None with nothing to average."""

    score: float | None
    precision: float | None
    music_beats: int
    kinematic_beats: int

    def as_json(self) -> dict[str, Any]:
        def rounded(x: float | None) -> float | None:
            return None if x is None else round(x, 4)
        return {"score": rounded(self.score), "precision": rounded(self.precision),
                "music_beats": self.music_beats, "kinematic_beats": self.kinematic_beats,
                "sigma_s": round(SIGMA_FRAMES / REFERENCE_FPS, 6)}


def mean_joint_speed(positions: np.ndarray, fps: float) -> np.ndarray:
    """(frames - 1,) the mean over joints of each joint's speed between
    consecutive frames of ``positions`` (frames, joints, 3), m/s, unsmoothed;
    of the first BODY_JOINTS joints only (the module doc: not the fingers)."""
    body = np.asarray(positions, dtype=float)[:, :BODY_JOINTS]
    steps = np.linalg.norm(np.diff(body, axis=0), axis=-1)
    return steps.mean(axis=1) * fps


def kinematic_beats(positions: np.ndarray, fps: float) -> np.ndarray:
    """Times (s) of the local minima of the smoothed mean joint speed."""
    speed = mean_joint_speed(positions, fps)
    if len(speed) < 3:
        return np.empty(0)
    smooth = gaussian_filter1d(speed, SMOOTH_FRAMES * fps / REFERENCE_FPS)
    minima = argrelextrema(smooth, np.less)[0]
    return (minima + 0.5) / fps


def alignment(from_beats: np.ndarray, to_beats: np.ndarray, sigma_s: float) -> float | None:
    """Mean over ``from_beats`` of the kernel at the distance to the nearest of ``to_beats``."""
    if len(from_beats) == 0:
        return None
    if len(to_beats) == 0:
        return 0.0
    to = np.sort(to_beats)
    after = np.searchsorted(to, from_beats)
    before = np.clip(after - 1, 0, len(to) - 1)
    after = np.clip(after, 0, len(to) - 1)
    near = np.minimum(np.abs(from_beats - to[before]), np.abs(from_beats - to[after]))
    return float(np.mean(np.exp(-near ** 2 / (2.0 * sigma_s ** 2))))


def beat_alignment(positions: np.ndarray, fps: float,
                   music_beats_s: Sequence[float] | np.ndarray) -> BeatAlignment:
    """The score of motion ``positions`` (frames, joints, 3) sampled at ``fps``
    from time 0, against the music's beat times in seconds (those inside the clip)."""
    duration = len(positions) / fps
    music = np.asarray(music_beats_s, dtype=float)
    music = music[(music >= 0.0) & (music <= duration)]
    kinematic = kinematic_beats(positions, fps)
    sigma_s = SIGMA_FRAMES / REFERENCE_FPS
    return BeatAlignment(alignment(music, kinematic, sigma_s),
                         alignment(kinematic, music, sigma_s) if len(music) else None,
                         len(music), len(kinematic))
