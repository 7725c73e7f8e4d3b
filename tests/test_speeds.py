"""Human speeds and an ictus a 60 fps viewer sees, on real pieces and every
rig, checked on the solved pose through forward kinematics."""
from __future__ import annotations

import numpy as np
import pytest

from tests.support.motion_support import (
    HIGH_FPS,
    PIECES,
    RIGS,
    VIEW_FPS,
    beat_times,
    planned,
    wrist_path,
)

PRESETS = (None, "large_l1", "classical", "country", "jazz", "auto")


@pytest.mark.parametrize("piece", list(PIECES))
@pytest.mark.parametrize("preset", PRESETS)
def test_wrist_speed_and_acceleration_stay_human(piece, preset):
    P = planned(piece, "adult", preset)
    t, w = wrist_path(P, HIGH_FPS)
    dt = 1.0 / HIGH_FPS
    v = np.linalg.norm(np.diff(w, axis=0), axis=-1) / dt
    assert v.max() <= P.params.wrist_speed_max * 1.02, (v.max(), t[v.argmax()])
    # the velocity's change over one 60 fps frame: what a viewer can see (a
    # neighbour second difference at 240 fps reads a turn within a sample as
    # anything from nothing to a spike, by where the samples fall)
    step = int(round(HIGH_FPS / VIEW_FPS))
    vel = np.diff(w, axis=0) / dt
    acc = np.linalg.norm(vel[step:] - vel[:-step], axis=-1) / (step * dt)
    mid = 0.5 * (t[1:-step] + t[step + 1:])
    ictus = np.zeros(len(acc), dtype=bool)
    for tb in beat_times(P):
        ictus |= (mid > tb - P.params.ictus_brake_s) & (mid < tb + P.params.beat_hold_s + dt)
    over = acc[~ictus] > P.params.wrist_accel_max
    assert over.mean() < 0.005, over.mean()


@pytest.mark.parametrize("piece,rig", [(p, r) for p in PIECES for r in RIGS])
def test_the_beat_stop_is_seen_at_60_fps(piece, rig):
    """Sampled on a 60 fps grid (any phase), some frame step at the beat moves
    the wrist under a tenth of the approach's (or 2 cm/s): at 95% of beats."""
    P = planned(piece, rig)
    beats = beat_times(P)
    seen = []
    for phase in (0.0, 0.37):
        for tb in beats:
            grid = (np.floor(tb * VIEW_FPS) + phase + np.arange(-3, 4)) / VIEW_FPS
            w = P.joint(grid, "r_wrist")
            v = np.linalg.norm(np.diff(w, axis=0), axis=-1) * VIEW_FPS
            seen.append(v[2:5].min() < max(0.02, 0.1 * v[:2].max()))
    assert np.mean(seen) >= 0.95, np.mean(seen)
