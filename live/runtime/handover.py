"""A new plan taken over on the frame thread without a step.

Live follow re-plans from the body's state at the render clock when the worker
reads a note (docs/DESIGN.md §3.4). On a loaded machine the worker can finish
that plan a frame or two after its start: those frames were drawn from the
plan before, and the new one, sampled from there on, would start a few
millimetres to centimetres away. So the first frame of a new plan measures
that gap (the old plan and the new at the same render time) and the frame
thread carries it, easing it out over ``EASE_S``. A plan that arrived in time
has a gap of the order of a frame's change in acceleration, and is unchanged
but for that. The score planner's frames go through it too: a segment planned
under a flood can take longer than its margin (runtime/performer.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from live.motion.motion_plan import MotionPlan

EASE_S = 0.1      # how long a late plan's gap takes to close (six frames at 60 fps)

Rows = np.ndarray     # MotionPlan.sample_rows: one frame's targets (6, 3)


def _length(v: np.ndarray) -> float:
    return math.sqrt(float(v[0]) ** 2 + float(v[1]) ** 2 + float(v[2]) ** 2)


def eased_weight(elapsed_s: float) -> float:
    """1 at the handover, 0 from ``EASE_S`` on; smooth at both ends."""
    if elapsed_s >= EASE_S:
        return 0.0
    u = max(elapsed_s, 0.0) / EASE_S
    return 1.0 - u * u * (3.0 - 2.0 * u)


@dataclass(slots=True)
class Handover:
    """The frame thread's memory of the plan it last drew from (one per performer)."""

    plan: MotionPlan | None = None
    gap: Rows | None = None
    since_s: float = 0.0
    handovers: int = 0
    widest_m: float = 0.0       # the largest wrist gap a new plan was taken over with

    def rows(self, plan: MotionPlan, render_s: float) -> Rows:
        """``plan.sample_rows(render_s)``, carrying what is left of a late plan's gap."""
        rows = plan.sample_rows(render_s)
        if plan is not self.plan:
            if self.plan is not None:
                gap = self.plan.sample_rows(render_s) - rows
                if self.gap is not None:     # a handover still easing: its rest is carried on
                    gap = gap + eased_weight(render_s - self.since_s) * self.gap
                self.gap, self.since_s = gap, render_s
                self.handovers += 1
                self.widest_m = max(self.widest_m, _length(gap[0]), _length(gap[1]))
            self.plan = plan
        if self.gap is None:
            return rows
        weight = eased_weight(render_s - self.since_s)
        if weight == 0.0:
            self.gap = None
            return rows
        return rows + weight * self.gap
