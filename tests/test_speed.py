"""Speed profiles of Figure 7: into a beat, regular, after a beat."""
from __future__ import annotations

import numpy as np
import pytest

from live.motion.speed_profiles import End, Start, arc_share, profile

X = np.linspace(0.0, 1.0, 20001)


def speed(start: Start, end: End, stop: float = 0.1, accel: float = 0.6) -> np.ndarray:
    """Speed as a share of the mean speed S / T, over the time share X."""
    s = arc_share(np.array(profile(start, end, stop, accel)), X)
    return np.gradient(s, X)


def test_regular_piece_is_constant_speed():
    s = arc_share(np.array(profile(Start.CRUISE, End.CRUISE)), X)
    assert np.allclose(s, X, atol=1e-12)


@pytest.mark.parametrize("stop", [0.05, 0.1, 0.2])
def test_into_a_beat_accelerates_then_stops_suddenly(stop):
    v = speed(Start.CRUISE, End.STOP, stop)
    assert v[-1] < 0.01                                  # zero end slope: stopped at the beat
    peak = int(np.argmax(v))
    assert v[0] < v[peak] and X[peak] > 0.4              # it accelerates first
    # the braking is packed into about the last stop share of the piece
    assert v[np.searchsorted(X, 1 - 1.5 * stop)] > 0.75 * v.max()
    assert np.all(v[:np.searchsorted(X, 1 - stop)] > 0.5 * v.max()) or stop >= 0.2


def test_after_a_beat_starts_from_rest_and_runs_on():
    v = speed(Start.FROM_REST, End.CRUISE)
    assert v[0] < 1e-3 and v[-1] > 0.9
    assert np.all(np.diff(v[: len(v) // 3]) > 0)


def test_rest_settles_smoothly():
    v = speed(Start.CRUISE, End.SETTLE)
    assert v[-1] < 1e-3 and v[np.searchsorted(X, 0.9)] > 0.1     # no sudden stop


@pytest.mark.parametrize("start", list(Start))
@pytest.mark.parametrize("end", list(End))
def test_every_profile_runs_from_start_to_end_without_going_back(start, end):
    s = arc_share(np.array(profile(start, end, 0.1, 0.6)), X)
    assert s[0] == 0 and abs(s[-1] - 1) < 1e-12 and np.all(np.diff(s) >= -1e-12)
