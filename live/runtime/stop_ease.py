"""The way to the ready pose when the show stops (SIGTERM, Ctrl-C, a dead thread).

A stopped show used to send the ready pose as its last frame: the hand jumped
there in one frame (17 cm in every receiver). Now the frame thread goes on for
``EASE_S`` once the stop is asked, each performer's frame targets blended
toward the ready pose's by a smoothstep weight while the plan itself slows to
a halt (its render time advances by ``1 - weight`` of each frame), and no
target moves further in a frame than the wrist speed limit
(``motion.wrist_speed_max``) allows. Input loss needs none of this: the
performers hear All Notes Off and plan their own way to rest.

Pure functions on the frame's target rows (``MotionPlan.sample_rows``); the
daemon keeps one ``Leaving`` per performer on its frame thread.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

EASE_S = 0.35       # from the stop to the ready pose (at least 0.3 s)
LATEST_S = 0.6      # the ease is cut off here, whatever is left (the stop takes at most 1 s)

Rows = tuple[tuple[float, float, float], ...]


def ease_weight(elapsed_s: float, ease_s: float = EASE_S) -> float:
    """0 at the stop, 1 from ``ease_s`` on; smooth at both ends."""
    u = min(max(elapsed_s / ease_s, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def _toward(a: tuple[float, float, float], b: tuple[float, float, float],
            limit: float) -> tuple[float, float, float]:
    """``b``, or the point ``limit`` from ``a`` on the way to it."""
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d <= limit:
        return b
    k = limit / d
    return (a[0] + k * dx, a[1] + k * dy, a[2] + k * dz)


def blended(rows: Rows, ready: Rows, weight: float) -> Rows:
    if weight >= 1.0:
        return ready
    return tuple((a[0] + weight * (r[0] - a[0]), a[1] + weight * (r[1] - a[1]),
                  a[2] + weight * (r[2] - a[2])) for a, r in zip(rows, ready, strict=True))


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
            want = (_toward(self.shown[0], want[0], step_m),
                    _toward(self.shown[1], want[1], step_m)) + want[2:]
        return want, Leaving(self.start_s, self.render_s + period * (1.0 - weight), want)

    def done(self, deadline: float, ready: Rows) -> bool:
        """At the ready pose (or out of time)."""
        if deadline - self.start_s >= LATEST_S:
            return True
        return self.shown is not None and deadline - self.start_s >= EASE_S and self.shown == ready
