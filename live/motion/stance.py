"""Where the weight is (docs/DESIGN.md §5.3): a pure function of the motion
plan and time, so live equals offline.

The weight rests on one leg: +1 the left, -1 the right. It moves to the
other leg only at a phrase boundary (a segment's start), the first after
each ``weight_shift_s`` seconds: the side of a segment is the parity of
``floor(start / weight_shift_s)`` (the auto style shortens it in lively
music: the presets' 12-32 s). The shift eases over ``SHIFT_S``. After a
silence longer than ``GAP_S`` the weight comes back to the left leg (the
stance at rest and before the music), and a segment after such a silence
sets off from there.

The hips move ``hip_shift`` over the loaded leg and roll ``ROLL_PER_M``
radians per metre of it (the free side drops), and sink as much as the
loaded leg needs to stay bent (limbs.sink_for): the free knee bends more.
On beats they sink ``knee_dip`` more at full strength (the nod's depth
marks the beat), the knees flexing.
"""
from __future__ import annotations

import math

from live.body.limbs import sink_for
from live.body.rig import Rig
from live.config.sections import MotionSection
from live.motion.hands import GAP_S, ruling, smooth
from live.motion.planner import MotionPlan, SegmentPlan

DEFAULTS = MotionSection()

SHIFT_S = 1.8          # a weight shift eases over this long
REST_SIDE = 1.0        # the weight's leg at rest: the left
ROLL_PER_M = 1.5       # pelvis roll (rad) per metre of hip shift: 2 cm gives 1.7 degrees


def _side(p: SegmentPlan) -> float:
    period = max(p.params.weight_shift_s, 1e-3)
    return REST_SIDE if math.floor(p.start_s / period) % 2 == 0 else -REST_SIDE


def weight(plan: MotionPlan, t: float) -> tuple[float, SegmentPlan | None]:
    """The weight's side at ``t`` (-1 .. 1, eased) and the ruling segment."""
    cur, prev = ruling(plan, t)
    if cur is None:
        return REST_SIDE, None
    side = _side(cur)
    before = _side(prev) if prev is not None else REST_SIDE
    w = before + smooth((t - cur.start_s) / SHIFT_S) * (side - before)
    u = smooth((t - cur.end_s - GAP_S) / SHIFT_S)
    return w + u * (REST_SIDE - w), cur


def controls(rig: Rig, plan: MotionPlan, t: float, nod: float) -> tuple[float, float, float]:
    """(hip shift x in metres, sink in metres, pelvis roll in radians) at ``t``."""
    w, cur = weight(plan, t)
    shift = settings(plan, cur).hip_shift * w
    roll = ROLL_PER_M * shift
    sink = sink_for(rig, shift, roll)
    if cur is not None and cur.params.knee_dip > 0.0:
        depth = math.radians(max(cur.params.nod_deg, 0.5))
        sink += cur.params.knee_dip * min(1.0, max(0.0, nod / depth))
    return shift, sink, roll


def settings(plan: MotionPlan, cur: SegmentPlan | None) -> MotionSection:
    """The motion settings at a moment: the ruling segment's, else (before the
    first) the first's, else the defaults."""
    if cur is not None:
        return cur.params
    return plan.plans[0].params if plan.plans else DEFAULTS
