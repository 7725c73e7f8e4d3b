"""The way to the ready pose when the show stops (SIGTERM, Ctrl-C, a dead thread).

A stopped show used to send the ready pose as its last frame: the hand jumped
there in one frame (17 cm in every receiver). Now the frame thread goes on for
``EASE_S`` once the stop is asked, each performer's frame targets blended
toward the ready pose's by a smoothstep weight while the plan itself slows to
a halt (its render time advances by ``1 - weight`` of each frame), and no
target moves further in a frame than the wrist speed limit
(``motion.wrist_speed_max``) allows. Input loss needs none of this: the
performers hear All Notes Off and plan their own way to rest.

Pure functions on the frame's target rows (``MotionPlan.sample_rows``, (6, 3),
or any array-like of that shape); the daemon keeps one ``Leaving`` per
performer on its frame thread.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

EASE_S = 0.35       # from the stop to the ready pose (at least 0.3 s)
LATEST_S = 0.6      # the ease is cut off here, whatever is left (the stop takes at most 1 s)

Rows = Any            # (6, 3) array-like: MotionPlan.sample_rows


def ease_weight(elapsed_s: float, ease_s: float = EASE_S) -> float:
    """0 at the stop, 1 from ``ease_s`` on; smooth at both ends."""
    u = min(max(elapsed_s / ease_s, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def _toward(a: np.ndarray, b: np.ndarray, limit: float) -> tuple[np.ndarray, bool]:
    """``b``, or the point ``limit`` from ``a`` on the way to it; whether it is ``b``."""
    dx, dy, dz = float(b[0] - a[0]), float(b[1] - a[1]), float(b[2] - a[2])
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d <= limit:
        return b, True
    k = limit / d
    return np.array([a[0] + k * dx, a[1] + k * dy, a[2] + k * dz]), False


def blended(rows: Rows, ready: Rows, weight: float) -> Rows:
    if weight >= 1.0:
        return ready
    a = np.asarray(rows, dtype=float)
    return a + weight * (np.asarray(ready, dtype=float) - a)


@dataclass(frozen=True, slots=True)
class Leaving:
    """One performer's way out: from the stop at ``start_s`` (frame deadline),
    the plan's render time ``render_s`` reached so far (slowing), the rows
    last shown."""

    start_s: float
    render_s: float
    shown: Rows | None = None

    def step(self, deadline: float, period: float, plan_rows: Rows, ready: Rows,
             step_m: float) -> tuple[Rows, Leaving]:
        """The rows to show at ``deadline`` (``plan_rows``: the plan sampled at
        ``self.render_s``) and the state for the next frame. ``step_m``: the
        furthest the wrist targets (the first two rows) move in a frame."""
        weight = ease_weight(deadline - self.start_s)
        want = blended(plan_rows, ready, weight)
        if self.shown is not None:
            shown, rows = np.asarray(self.shown, dtype=float), np.array(want, dtype=float)
            rows[0], there_right = _toward(shown[0], rows[0], step_m)
            rows[1], there_left = _toward(shown[1], rows[1], step_m)
            # at the ready pose: its rows as given
            want = want if weight >= 1.0 and there_right and there_left else rows
        return want, Leaving(self.start_s, self.render_s + period * (1.0 - weight), want)

    def done(self, deadline: float, ready: Rows) -> bool:
        """At the ready pose (or out of time)."""
        if deadline - self.start_s >= LATEST_S:
            return True
        return self.shown is not None and deadline - self.start_s >= EASE_S \
            and np.array_equal(self.shown, ready)
