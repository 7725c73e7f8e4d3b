"""The layers after the IK (docs/DESIGN.md §5.3): fingers and legs laid on a
solved pose, the one function the offline render (``render_plan``, all
frames) and the live frame thread (``Performer.pose_at``, one frame) both
call, so live equals offline by construction.

    with_limbs(rig, plan, times, pose, nods) -> Pose

``nods`` are the head's nod at each time (the IK's head row: the ictus is
where it is deepest). Each layer is on while ``motion.hands`` /
``motion.legs`` is (the ruling segment's settings); a rig without finger
joints gets the legs only.
"""
from __future__ import annotations

import numpy as np

from live.body import limbs
from live.body.rig import Pose, Rig
from live.motion.hands import curls, ruling
from live.motion.planner import MotionPlan
from live.motion.stance import controls, settings

_OFF = (0.0, 0.0, 0.0)


def limb_rows(rig: Rig, plan: MotionPlan, t: float, nod: float
              ) -> tuple[list[float] | None, tuple[float, float, float] | None]:
    """One frame's finger curls (10) and leg controls (shift, sink, roll), each
    None where its layer is off."""
    cur, _ = ruling(plan, t)
    params = settings(plan, cur)
    hands = curls(plan, t, nod) if params.hands and rig.has_fingers else None
    legs = controls(rig, plan, t, nod) if params.legs else None
    return hands, legs


def with_limbs(rig: Rig, plan: MotionPlan, times: np.ndarray | float, pose: Pose,
               nods: np.ndarray | float) -> Pose:
    """``pose`` (one frame at time ``times``, or frames matching ``times``)
    with the fingers curled and the legs carrying the weight."""
    single = pose.shape == ()
    times = np.atleast_1d(np.asarray(times, dtype=float))
    nods = np.atleast_1d(np.asarray(nods, dtype=float))
    n = len(times)
    rot = np.array(pose.rotations, dtype=float).reshape(n, len(rig), 4)
    root = np.array(pose.root_position, dtype=float).reshape(n, 3)
    hand = np.empty((n, 10))
    legs = np.empty((n, 3))
    use_hands = np.zeros(n, dtype=bool)
    use_legs = np.zeros(n, dtype=bool)
    for f in range(n):
        h, g = limb_rows(rig, plan, float(times[f]), float(nods[f]))
        if h is not None:
            hand[f], use_hands[f] = h, True
        legs[f], use_legs[f] = (g, True) if g is not None else (_OFF, False)
    if use_hands.any():
        c = limbs.hand_constants(rig)
        sub = rot[use_hands]
        limbs.fingers(c.axes, c.limits, c.joints, np.ascontiguousarray(hand[use_hands]), sub)
        rot[use_hands] = sub
    if use_legs.any():
        c2 = limbs.leg_constants(rig)
        sub, at = rot[use_legs], root[use_legs]
        limbs.legs(c2.legs, c2.pelvis, c2.spine, c2.sacro, np.ascontiguousarray(legs[use_legs]),
                   at, sub)
        rot[use_legs], root[use_legs] = sub, at
    if single:
        return Pose(root[0], rot[0])
    return Pose(root.reshape(pose.root_position.shape), rot.reshape(pose.rotations.shape))
