"""A quiet idle when nothing plays (docs/MOTION.md "Never frozen"): a slow
breath and a small weight shift, eased in once every part of the plan is
over and eased out as the next part sets off, so the body is never a statue.

Pure functions of time and of the plan's parts. Where the body moves is
where any timeline's part rules and has not ended; the rest are gaps. In a
gap that began at ``g0`` the idle's weight rises (smoothstep) over
``IN_S``; from the gap's end ``g1`` (the next part's start) it falls over
``OUT_S``. A part appended live starts no earlier than the render clock, so
it changes the idle only from then on: live equals offline. The phases count
from the gap's start, so a plan shifted in time idles the same way.

What moves (the LOA1 torso is one joint at vl5, so the chest itself cannot
rise): both wrists rise and come forward a little with each breath and the
head lifts with it, where nothing else moves; the torso rolls a degree to
either side as the weight shifts, wherever head and torso have had nothing
to do for ``TORSO_GAP_S`` (between the sparse beats of a part that seldom
meets the rhythm too), and the hands hold still in the world meanwhile (the
planner turns wrist targets back by the roll, as for the sway).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from live.motion import sampling
from live.motion.timeline import MOVE_TOL, Extremes, Pieces

IN_S = 1.5            # the idle eases in over this, once everything is still
OUT_S = 0.5           # ... and out over this as the next part sets off (under ease_s: done
                      # before the lead-in from the ready pose reaches its first keyframe)
BREATH_S = 4.0        # a breath's period
BREATH_RISE = 0.014   # the wrists' rise at the top of a breath (arm lengths; ~8 mm)
BREATH_FORWARD = 0.005  # ... and how far they come forward
BREATH_HEAD = math.radians(-0.8)  # the head lifts (a nod backward) with the breath
SHIFT_S = 10.0        # the weight shift's period, side to side and back
SHIFT_ROLL = math.radians(1.2)    # the torso's roll at either side
MIN_GAP_S = 0.5       # a stillness shorter than this is part of the music (the idle would not show)

TORSO_GAP_S = 2.0     # head and torso with nothing to do this long (sparse beats): the weight shifts
STILL_TOL = MOVE_TOL  # m or rad: a part moving less than this holds (live/motion/timeline.py)
Gaps = tuple[tuple[float, ...], tuple[float, ...]]   # (starts, ends) of the still stretches


@dataclass(frozen=True, slots=True)
class Stillness:
    body: Gaps            # nothing moves at all: the breath
    torso: Gaps           # head and torso have nothing to do: the weight shift
    # (body starts, body ends, torso starts, torso ends) as arrays, for the kernels
    arrays: tuple[Any, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "arrays", tuple(np.array(g, dtype=float) for g in
                                                 (*self.body, *self.torso)))


def moving_spans(part: object, until: float) -> list[tuple[float, float]]:
    """When a timeline part moves, up to ``until`` (the next part's start): a
    hand's pieces that go somewhere (a still piece, the hold after a beat,
    does not), an angle's eases between two different extremes (holding one
    across a silence does not)."""
    if not isinstance(part, (Extremes, Pieces)):
        return []
    out = []
    for a, b in part.moving():
        b = min(b, until)
        if b > a:
            out.append((a, b))
    return out


def still_gaps(lines: Iterable[tuple[tuple[float, ...], tuple[object, ...]]],
               origin: float, min_gap_s: float = MIN_GAP_S) -> Gaps:
    """The stretches from ``origin`` on, at least ``min_gap_s`` long, where no
    part of any timeline moves. Each line is (starts, parts); a part rules
    from its start until the next part's start."""
    busy: list[tuple[float, float]] = []
    for starts, parts in lines:
        for k, part in enumerate(parts):
            until = starts[k + 1] if k + 1 < len(parts) else math.inf
            busy += moving_spans(part, until)
    busy.sort()
    g0s: list[float] = []
    g1s: list[float] = []
    free = origin
    for a, b in busy:
        if b <= free:
            continue
        if a > free + min_gap_s:
            g0s.append(free)
            g1s.append(a)
        free = max(free, b)
    g0s.append(free)
    g1s.append(math.inf)
    return tuple(g0s), tuple(g1s)


# the kernels, called with a Stillness's arrays spread
_IDLE_POINT: Callable[..., Any] = sampling.idle_point
_IDLE_MANY: Callable[..., Any] = sampling.idle_many
# what sampling.idle_point reads, in its order
CONSTS = np.array([IN_S, OUT_S, BREATH_S, BREATH_RISE, BREATH_FORWARD, BREATH_HEAD, SHIFT_S,
                   SHIFT_ROLL])


def body_breath(still: Stillness, t: float) -> tuple[float, float] | None:
    """(the breath's weight, the time since its stillness began) at ``t``,
    None where the body does not idle: the face's breath (live/motion/face.py)
    takes the idle's phase from it, so chest and wrists breathe as one."""
    w, since = sampling.gap_weight(still.arrays[0], still.arrays[1], IN_S, OUT_S, float(t))
    return (w, since) if w > 0.0 else None


def idle_at(still: Stillness, t: float, scale: float, arm: float) -> tuple[float, ...] | None:
    """(rise, forward, head, roll) at ``t``: the wrists' rise and forward
    offsets (m), the head's nod and the torso's roll (radians); None where
    nothing idles. The kernel the plan's rows are sampled with
    (sampling.idle_point): in a still stretch the weight rises by a
    smoothstep over IN_S from its start and falls over OUT_S from its end;
    the breath is a raised cosine of period BREATH_S, the weight shift a sine
    of period SHIFT_S, both counted from the stretch's start."""
    if scale == 0.0:
        return None
    *values, idles = _IDLE_POINT(*still.arrays, CONSTS, scale, arm, float(t))
    return tuple(values) if idles else None


def idle_many(still: Stillness, times: np.ndarray, scale: float, arm: float) -> np.ndarray:
    """``idle_at`` at many times at once, (..., 4) (zeros where nothing idles)."""
    times = np.asarray(times, dtype=float)
    flat = np.ascontiguousarray(times.reshape(-1))
    return _IDLE_MANY(*still.arrays, CONSTS, scale, arm, flat).reshape(times.shape + (4,))
