"""The layers after the IK (docs/DESIGN.md §5.3): fingers and legs laid on a
solved pose, the one function the offline render (``render_plan``, all
frames) and the live frame thread (``Performer.pose_at``, one frame) both
call, so live equals offline by construction.

    with_limbs(rig, plan, times, pose, nods) -> Pose

``nods`` are the head's nod at each time (the IK's head row: the ictus is
where it is deepest). Each layer is on while ``motion.hands`` /
``motion.legs`` is (the ruling segment's settings, the first's before it); a
rig without finger joints gets the legs only.

One kernel, ``limb_frame``, works out a frame's finger curls (hands.py) and
leg controls (stance.py) from the plan's limb table (``MotionPlan.limb_table``,
gathered once per plan); the live frame calls it once, the offline render
loops over frames calling it (``limb_frames``); then the finger and leg
kernels (live/body/limbs.py) turn them into joint rotations.
"""
from __future__ import annotations

import numpy as np

from live.body import limbs
from live.body.rig import Pose, Rig
from live.jit import kernel
from live.motion.hands import hand_row, ruling
from live.motion.motion_plan import LIMB_COLUMNS, MotionPlan
from live.motion.stance import leg_row

HANDS_ON, LEGS_ON = 1, 2           # limb_frame's flags
_HANDS, _LEGS = LIMB_COLUMNS.index("hands"), LIMB_COLUMNS.index("legs")


@kernel
def limb_frame(t: float, nod: float, starts: np.ndarray, table: np.ndarray, fingers: bool,
               rows: np.ndarray, sacro: np.ndarray, root: np.ndarray, hands: np.ndarray,
               legs: np.ndarray, f: int) -> int:
    """One frame's finger curls into hands[f] (10) and leg controls (shift,
    sink, roll) into legs[f], each where its layer is on (the flags
    HANDS_ON | LEGS_ON returned); ``fingers``: the rig has finger joints."""
    k, prev = ruling(starts, table, t)
    row = max(k, 0)
    flags = 0
    if fingers and table[row, _HANDS] != 0.0:
        hand_row(t, nod, k, prev, table, hands, f)
        flags |= HANDS_ON
    if table[row, _LEGS] != 0.0:
        leg_row(t, nod, k, prev, table, rows, sacro, root, legs, f)
        flags |= LEGS_ON
    return flags


@kernel
def limb_frames(times: np.ndarray, nods: np.ndarray, starts: np.ndarray, table: np.ndarray,
                fingers: bool, rows: np.ndarray, sacro: np.ndarray, root: np.ndarray,
                hands: np.ndarray, legs: np.ndarray, flags: np.ndarray) -> None:
    """``limb_frame`` at each time."""
    for f in range(times.shape[0]):
        flags[f] = limb_frame(times[f], nods[f], starts, table, fingers, rows, sacro, root,
                              hands, legs, f)


def limb_rows(rig: Rig, plan: MotionPlan, times: np.ndarray, nods: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The finger curls (frames, 10) and leg controls (frames, 3: shift,
    sink, roll) at ``times``, and per frame the layers on (HANDS_ON |
    LEGS_ON); a row whose layer is off is unset."""
    times = np.ascontiguousarray(times, dtype=float).reshape(-1)
    nods = np.ascontiguousarray(nods, dtype=float).reshape(-1)
    n = len(times)
    starts, table = plan.limb_table()
    c = limbs.leg_constants(rig)
    hands, legs = np.empty((n, 10)), np.empty((n, 3))
    flags = np.zeros(n, dtype=np.int64)
    limb_frames(times, nods, starts, table, rig.has_fingers, c.legs, c.sacro, c.root, hands,
                legs, flags)
    return hands, legs, flags


def with_limbs(rig: Rig, plan: MotionPlan, times: np.ndarray | float, pose: Pose,
               nods: np.ndarray | float) -> Pose:
    """``pose`` (one frame at time ``times``, or frames matching ``times``)
    with the fingers curled and the legs carrying the weight."""
    if pose.shape == ():
        return _one(rig, plan, float(times), pose, float(nods))
    times = np.atleast_1d(np.asarray(times, dtype=float))
    nods = np.atleast_1d(np.asarray(nods, dtype=float))
    n = len(times)
    rot = np.array(pose.rotations, dtype=float).reshape(n, len(rig), 4)
    root = np.array(pose.root_position, dtype=float).reshape(n, 3)
    hand, legs, flags = limb_rows(rig, plan, times, nods)
    use_hands = (flags & HANDS_ON) != 0
    use_legs = (flags & LEGS_ON) != 0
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
    return Pose(root.reshape(pose.root_position.shape), rot.reshape(pose.rotations.shape))


def _one(rig: Rig, plan: MotionPlan, t: float, pose: Pose, nod: float) -> Pose:
    """``with_limbs`` of one frame (the live path): the same kernels, on one row."""
    starts, table = plan.limb_table()
    c = limbs.leg_constants(rig)
    rot = np.array(pose.rotations, dtype=float).reshape(1, len(rig), 4)
    root = np.array(pose.root_position, dtype=float).reshape(1, 3)
    hand, legs = np.empty((1, 10)), np.empty((1, 3))
    flags = limb_frame(t, nod, starts, table, rig.has_fingers, c.legs, c.sacro, c.root, hand,
                       legs, 0)
    if flags & HANDS_ON:
        h = limbs.hand_constants(rig)
        limbs.fingers(h.axes, h.limits, h.joints, hand, rot)
    if flags & LEGS_ON:
        limbs.legs(c.legs, c.pelvis, c.spine, c.sacro, legs, root, rot)
    return Pose(root[0], rot[0])
