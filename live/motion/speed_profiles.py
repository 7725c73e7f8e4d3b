"""Speed profiles (paper Figure 7, docs/DESIGN.md §4.4): how far along its piece the hand
is at each moment, as a cubic Bezier in (time, arc length).

Each profile runs from (0, 0) to (T, S); with both axes normalised it is the
curve with controls (0, 0), (t1, s1), (t2, s2), (1, 1). Its slope is the speed
as a share of the piece's mean speed S / T. A profile is chosen by how the
piece starts (after a regular note: cruising; after a beat or a rest: from
rest) and how it ends (at a regular note: cruising; at a beat: a sudden stop;
at a rest: settling):

- into a beat: it starts below the mean speed and accelerates, then the curve's
  end slope is zero and its last inner control sits at 1 - stop_fraction, so
  the braking is packed into about that last share of the piece;
- regular: controls on the diagonal, constant speed;
- after a beat: the first inner control on the time axis (zero start slope),
  the hand sets off from rest.
"""
from __future__ import annotations

from enum import IntEnum
from functools import lru_cache

import numpy as np

from live.motion.bezier import cubic_1d, invert_cubic_1d


class Start(IntEnum):
    CRUISE = 0     # leaving a regular note: at the mean speed
    FROM_REST = 1  # leaving a beat, a rest or the ready pose: zero speed


class End(IntEnum):
    CRUISE = 0     # arriving at a regular note: at the mean speed
    STOP = 1       # arriving at a beat: accelerate, then stop suddenly
    SETTLE = 2     # arriving at a rest or the ready pose: slow down smoothly


# (t1, s1) by start kind; into a beat s1 is scaled by "accel" (see profile).
_START = {
    Start.CRUISE: (1.0 / 3.0, 1.0 / 3.0),
    Start.FROM_REST: (1.0 / 3.0, 0.0),
}
# (t2, s2) by end kind; "stop" is replaced by 1 - stop_fraction.
_END: dict[End, tuple[float | str, float]] = {
    End.CRUISE: (2.0 / 3.0, 2.0 / 3.0),
    End.STOP: ("stop", 1.0),
    End.SETTLE: (2.0 / 3.0, 1.0),
}


def profile(start: Start, end: End, stop_fraction: float = 0.1,
            accel: float = 0.6) -> tuple[float, float, float, float]:
    """Normalised inner controls (t1, s1, t2, s2) of one piece's profile."""
    t1, s1 = _START[start]
    if start is Start.CRUISE and end is End.STOP:
        s1 *= accel                       # begin slower than the mean: it accelerates
    t2, s2 = _END[end]
    return (t1, s1, 1.0 - stop_fraction if t2 == "stop" else float(t2), s2)


def profiles(starts: np.ndarray, ends: np.ndarray, stop_fraction: float,
             accel: float) -> np.ndarray:
    """Profiles (n, 4) for arrays of start and end kinds."""
    table = _table(stop_fraction, accel)
    return np.array([table[int(s), int(e)] for s, e in zip(starts, ends, strict=True)],
                    dtype=float).reshape(-1, 4)


@lru_cache(maxsize=64)
def profile_table(stop_fraction: float, accel: float) -> np.ndarray:
    """Every profile by (start, end) kind as an array (2, 3, 4), read-only
    (for the kernels)."""
    table = _table(stop_fraction, accel)
    out = np.array([[table[int(s), int(e)] for e in End] for s in Start], dtype=float)
    out.flags.writeable = False
    return out


@lru_cache(maxsize=64)
def _table(stop_fraction: float, accel: float) -> dict[tuple[int, int], tuple[float, ...]]:
    """Every (start, end) kind's profile, made once per set of params (the
    planner's fits ask for it at every try)."""
    return {(int(s), int(e)): profile(s, e, stop_fraction, accel) for s in Start for e in End}


def arc_share(prof: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Arc-length share (...) reached at time share ``x`` (...) for profiles
    (..., 4): invert the time cubic, then evaluate the arc cubic."""
    v = invert_cubic_1d(prof[..., 0], prof[..., 2], x)
    return cubic_1d(prof[..., 1], prof[..., 3], v)
