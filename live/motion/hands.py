"""Hand shapes (docs/DESIGN.md §5.3): each digit's curl, a pure function of
the motion plan and time, so live equals offline.

- At rest (before the music, in long silences) both hands hang in a relaxed
  curl (``RELAXED``).
- The right hand conducts in its style's shape, ``hand_grip`` of the way
  from an open palm (``OPEN``: legato, classical) to fingers gathered as if
  holding a baton (``BATON``: the thumb on the index, the others closed
  round it: country, jazz between); ``auto`` blends it with the style.
- The left hand opens in broad, loud gestures and closes in soft ones: from
  ``SOFT`` at loudness level 0 to ``OPEN`` at 1 (the segment's level).
- Each hand firms a little at the ictus and releases after it: ``hand_firm``
  of the curl's room to ``CURL_MAX``, following the head's nod into the beat
  (its extreme is the beat; it rises after it over ``nod_s``).

A new segment's shape eases in from the one before over ``EASE_S``; after a
silence longer than ``GAP_S`` the hands ease back to the relaxed curl.
Only time differences (from the ruling segment's start and end, between a
segment and the one before) count, never the clock's origin, so the live
daemon's clock gives the offline curls.

The kernels read the plan's limb table (``MotionPlan.limb_table``);
layers.py calls them.
"""
from __future__ import annotations

import math

import numpy as np

from live.body.limbs import CURL_MAX
from live.jit import inline_kernel
from live.motion.motion_plan import LIMB_COLUMNS
from live.motion.sampling import bisect_right

# Curls (0 straight .. 1 each joint at its limit), thumb, index, middle, ring, pinky
RELAXED = (0.3, 0.25, 0.3, 0.35, 0.4)
OPEN = (0.22, 0.18, 0.19, 0.21, 0.23)
BATON = (0.75, 0.55, 0.72, 0.8, 0.85)
SOFT = (0.45, 0.45, 0.55, 0.62, 0.68)
EASE_S = 0.6      # a new segment's shape eases in over this long
GAP_S = 3.0       # a silence longer than this after a segment: back to the relaxed curl
RELAX_S = 1.5     # ... eased over this long

# the shapes as the kernels read them (rows RELAXED, OPEN, BATON, SOFT)
_SHAPES = np.array([RELAXED, OPEN, BATON, SOFT])
# the plan's limb table columns (MotionPlan.limb_table)
START, END, GRIP, LEVEL, FIRM, NOD = (LIMB_COLUMNS.index(c) for c in (
    "start_s", "end_s", "hand_grip", "level", "hand_firm", "nod_deg"))


@inline_kernel
def smooth(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


@inline_kernel
def ruling(starts: np.ndarray, table: np.ndarray, t: float) -> tuple[int, int]:
    """The row of the segment that has started by ``t`` last (-1: none yet),
    and the one before it if it ended at most GAP_S before that one started
    (else -1: a silence lies between them, and a live plan may have dropped
    it)."""
    k = bisect_right(starts, t, 0, starts.shape[0]) - 1
    if k < 0:
        return -1, -1
    prev = k - 1
    if prev >= 0 and table[k, START] - table[prev, END] > GAP_S:
        prev = -1
    return k, prev


@inline_kernel
def _digit(table: np.ndarray, k: int, d: int) -> float:
    """Segment ``k``'s curl of digit ``d``: the right hand's (0-4) ``hand_grip``
    of the way from OPEN to BATON, the left's (5-9) from SOFT to OPEN with the
    level."""
    if d < 5:
        o = _SHAPES[1, d]
        return o + table[k, GRIP] * (_SHAPES[2, d] - o)
    v = min(1.0, max(0.0, table[k, LEVEL]))
    s = _SHAPES[3, d - 5]
    return s + v * (_SHAPES[1, d - 5] - s)


@inline_kernel
def hand_row(t: float, nod: float, k: int, prev: int, table: np.ndarray, out: np.ndarray,
             f: int) -> None:
    """out[f] = the ten digits' curls at ``t``: right thumb .. pinky, then the
    left's, segment ``k`` ruling (``prev`` the one before, -1 none); ``nod``
    is the head's nod at ``t`` (radians, the IK's head row), which marks the
    ictus. The ruling shape eases in from the one before over EASE_S; after
    GAP_S past its end it relaxes over RELAX_S."""
    away = 0.0
    firm = 0.0
    u = 1.0
    eased = False
    if k >= 0:
        start = table[k, START]
        if t - start < EASE_S:
            u = smooth((t - start) / EASE_S)
            eased = True
        away = 1.0 - smooth((t - table[k, END] - GAP_S) / RELAX_S)
        if away > 0.0:
            depth = math.radians(max(table[k, NOD], 0.5))
            firm = table[k, FIRM] * min(1.0, max(0.0, nod / depth)) * away
    for d in range(10):
        r = _SHAPES[0, d % 5]
        c = r
        if k >= 0:
            c = _digit(table, k, d)
            if eased:
                b = _digit(table, prev, d) if prev >= 0 else r
                c = b + u * (c - b)
        c = r + away * (c - r)
        out[f, d] = min(CURL_MAX, c + firm * (CURL_MAX - c))
