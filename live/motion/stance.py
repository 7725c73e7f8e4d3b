"""Where the weight is (docs/DESIGN.md §5.3): a pure function of the motion
plan and time, so live equals offline.

The weight rests on one leg: +1 the left, -1 the right. It moves to the
other leg only at a phrase boundary (a segment's start), the first at least
``weight_shift_s`` seconds after it last moved (the auto style shortens it
in lively music: the presets' 12-32 s); the first segment stands on the
left. The planner carries the side and the time of the last shift from
segment to segment (``planner.weight_side``: time differences only, so the
live daemon's clock, offset from the file's, shifts at the same segments)
and each SegmentPlan records them. The shift eases over ``SHIFT_S``. After
a silence longer than ``GAP_S`` the weight comes back to the left leg (the
stance at rest and before the music), and a segment after such a silence
sets off from there.

The hips move ``hip_shift`` over the loaded leg and roll ``ROLL_PER_M``
radians per metre of it (the free side drops), and sink as much as the
loaded leg needs to stay bent (limbs.sink): the free knee bends more.
On beats they sink ``knee_dip`` more at full strength (the nod's depth
marks the beat), the knees flexing.

The kernels read the plan's limb table (``MotionPlan.limb_table``); layers.py
calls them.
"""
from __future__ import annotations

import math

import numpy as np

from live.body.limbs import sink
from live.jit import inline_kernel
from live.motion.hands import END, GAP_S, NOD, START, smooth
from live.motion.motion_plan import LIMB_COLUMNS

SHIFT_S = 1.8          # a weight shift eases over this long
REST_SIDE = 1.0        # the weight's leg at rest: the left
ROLL_PER_M = 1.5       # pelvis roll (rad) per metre of hip shift: 2 cm gives 1.7 degrees

SIDE, HIP, DIP = (LIMB_COLUMNS.index(c) for c in ("weight_side", "hip_shift", "knee_dip"))


@inline_kernel
def weight(t: float, k: int, prev: int, table: np.ndarray) -> float:
    """The weight's side at ``t`` (-1 .. 1, eased), segment ``k`` ruling
    (``prev`` the one before, -1 none)."""
    if k < 0:
        return REST_SIDE
    side = table[k, SIDE]
    before = table[prev, SIDE] if prev >= 0 else REST_SIDE
    w = before + smooth((t - table[k, START]) / SHIFT_S) * (side - before)
    u = smooth((t - table[k, END] - GAP_S) / SHIFT_S)
    return w + u * (REST_SIDE - w)


@inline_kernel
def leg_row(t: float, nod: float, k: int, prev: int, table: np.ndarray, rows: np.ndarray,
            sacro: np.ndarray, root: np.ndarray, out: np.ndarray, f: int) -> None:
    """out[f] = (hip shift x in metres, sink in metres, pelvis roll in
    radians) at ``t``; ``rows``, ``sacro``, ``root`` the rig's leg constants
    (limbs.LegConstants). Before the first segment its settings apply."""
    w = weight(t, k, prev, table)
    shift = table[max(k, 0), HIP] * w
    roll = ROLL_PER_M * shift
    s = sink(rows, sacro, root, shift, roll)
    if k >= 0 and table[k, DIP] > 0.0:
        depth = math.radians(max(table[k, NOD], 0.5))
        s += table[k, DIP] * min(1.0, max(0.0, nod / depth))
    out[f, 0], out[f, 1], out[f, 2] = shift, s, roll
