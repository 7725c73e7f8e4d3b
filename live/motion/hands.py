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
"""
from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from live.body.limbs import CURL_MAX
from live.motion.planner import MotionPlan, SegmentPlan

# Curls (0 straight .. 1 each joint at its limit), thumb, index, middle, ring, pinky
RELAXED = (0.3, 0.25, 0.3, 0.35, 0.4)
OPEN = (0.22, 0.18, 0.19, 0.21, 0.23)
BATON = (0.75, 0.55, 0.72, 0.8, 0.85)
SOFT = (0.45, 0.45, 0.55, 0.62, 0.68)
EASE_S = 0.6      # a new segment's shape eases in over this long
GAP_S = 3.0       # a silence longer than this after a segment: back to the relaxed curl
RELAX_S = 1.5     # ... eased over this long


def smooth(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


def ruling(plan: MotionPlan, t: float) -> tuple[SegmentPlan | None, SegmentPlan | None]:
    """The segment that has started by ``t`` last, and the one before it if it
    ended at most GAP_S before that one started (else None: a silence lies
    between them, and a live plan may have dropped it)."""
    plans = plan.plans
    k = bisect_right(plans, t, key=lambda p: p.start_s) - 1
    if k < 0:
        return None, None
    cur = plans[k]
    prev = plans[k - 1] if k > 0 else None
    if prev is not None and cur.start_s - prev.end_s > GAP_S:
        prev = None
    return cur, prev


def _right(p: SegmentPlan) -> list[float]:
    g = p.params.hand_grip
    return [o + g * (b - o) for o, b in zip(OPEN, BATON, strict=True)]


def _left(p: SegmentPlan) -> list[float]:
    v = min(1.0, max(0.0, p.level))
    return [s + v * (o - s) for s, o in zip(SOFT, OPEN, strict=True)]


def _shape(cur: SegmentPlan | None, prev: SegmentPlan | None, t: float) -> tuple[list[float], float]:
    """Ten curls (right hand's five, the left's) of the ruling segment, eased
    from the one before, and how much of the segment's shape is in them
    (1 playing, 0 relaxed)."""
    if cur is None:
        return [*RELAXED, *RELAXED], 0.0
    shape = _right(cur) + _left(cur)
    if t - cur.start_s < EASE_S:
        u = smooth((t - cur.start_s) / EASE_S)
        before = (_right(prev) + _left(prev)) if prev is not None else [*RELAXED, *RELAXED]
        shape = [b + u * (s - b) for b, s in zip(before, shape, strict=True)]
    away = 1.0 - smooth((t - cur.end_s - GAP_S) / RELAX_S)
    return shape, away


def curls(plan: MotionPlan, t: float, nod: float) -> list[float]:
    """The ten digits' curls at ``t``: right thumb .. pinky, then the left's;
    ``nod`` is the head's nod at ``t`` (radians, the IK's head row), which
    marks the ictus."""
    cur, prev = ruling(plan, t)
    shape, away = _shape(cur, prev, t)
    firm = 0.0
    if cur is not None and away > 0.0:
        depth = math.radians(max(cur.params.nod_deg, 0.5))
        firm = cur.params.hand_firm * min(1.0, max(0.0, nod / depth)) * away
    out = []
    for k, c in enumerate(shape):
        r = RELAXED[k % 5]
        c = r + away * (c - r)
        out.append(min(CURL_MAX, c + firm * (CURL_MAX - c)))
    return out


def curls_many(plan: MotionPlan, times: np.ndarray, nods: np.ndarray) -> np.ndarray:
    """``curls`` at each time (frames, 10): the same function, frame by frame."""
    return np.array([curls(plan, float(t), float(n)) for t, n in zip(times, nods, strict=True)]
                    ).reshape(len(times), 10)
