"""A new plan taken over on the frame thread without a step.

Live follow re-plans from the body's state at the render clock when the worker
reads a note (docs/DESIGN.md §3.4). On a loaded machine the worker can finish
that plan a frame or two after its start: those frames were drawn from the
plan before, and the new one, sampled from there on, would start a few
millimetres to centimetres away. So the first frame of a new plan measures
that gap (the old plan and the new at the same render time) and the frame
thread carries it, easing it out over ``EASE_S``. A plan that arrived in time
has a gap of the order of a frame's change in acceleration, and is unchanged
but for that.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from live.body.ik import BodyTargets
from live.motion.planner import MotionPlan

EASE_S = 0.1      # how long a late plan's gap takes to close (six frames at 60 fps)


def _gap(shown: BodyTargets, new: BodyTargets) -> BodyTargets:
    hands = None if shown.hands is None or new.hands is None else shown.hands - new.hands
    return BodyTargets(shown.right_wrist - new.right_wrist, shown.left_wrist - new.left_wrist,
                       shown.torso - new.torso, shown.head - new.head, hands)


def _carried(targets: BodyTargets, gap: BodyTargets, weight: float) -> BodyTargets:
    hands = targets.hands if targets.hands is None or gap.hands is None \
        else targets.hands + weight * gap.hands
    return BodyTargets(targets.right_wrist + weight * gap.right_wrist,
                       targets.left_wrist + weight * gap.left_wrist,
                       targets.torso + weight * gap.torso, targets.head + weight * gap.head, hands)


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
    gap: BodyTargets | None = None
    since_s: float = 0.0
    handovers: int = 0
    widest_m: float = 0.0       # the largest wrist gap a new plan was taken over with

    def targets(self, plan: MotionPlan, render_s: float) -> BodyTargets:
        targets = plan.sample(render_s)
        if plan is not self.plan:
            if self.plan is not None:
                gap = _gap(self.plan.sample(render_s), targets)
                if self.gap is not None:     # a handover still easing: its rest is carried on
                    gap = _carried(gap, self.gap, eased_weight(render_s - self.since_s))
                self.gap, self.since_s = gap, render_s
                self.handovers += 1
                self.widest_m = max(self.widest_m, float(np.linalg.norm(gap.right_wrist)),
                                    float(np.linalg.norm(gap.left_wrist)))
            self.plan = plan
        if self.gap is None:
            return targets
        weight = eased_weight(render_s - self.since_s)
        if weight == 0.0:
            self.gap = None
            return targets
        return _carried(targets, self.gap, weight)
