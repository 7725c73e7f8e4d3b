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
from bisect import bisect_right
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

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


def _ease(x: float) -> float:
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    return x * x * (3.0 - 2.0 * x)


def _weight(gaps: Gaps, t: float) -> tuple[float, float] | None:
    """(the idle's weight, the time since its stillness began) at ``t``; None
    where it has none (the common case in music: a bisect and no more)."""
    g0s, g1s = gaps
    k = bisect_right(g0s, t) - 1
    if k < 0:
        return None
    g0, g1 = g0s[k], g1s[k]
    if t < g1:
        w = _ease((t - g0) / IN_S)
    elif t < g1 + OUT_S:
        w = _ease((g1 - g0) / IN_S) * (1.0 - _ease((t - g1) / OUT_S))
    else:
        return None
    return (w, t - g0) if w > 0.0 else None


def body_breath(still: Stillness, t: float) -> tuple[float, float] | None:
    """(the breath's weight, the time since its stillness began) at ``t``,
    None where the body does not idle: the face's breath (live/motion/face.py)
    takes the idle's phase from it, so chest and wrists breathe as one."""
    return _weight(still.body, t)


def idle_at(still: Stillness, t: float, scale: float, arm: float) -> tuple[float, ...] | None:
    """(rise, forward, head, roll) at ``t``: the wrists' rise and forward
    offsets (m), the head's nod and the torso's roll (radians); None where
    nothing idles."""
    if scale == 0.0:
        return None
    body, torso = _weight(still.body, t), _weight(still.torso, t)
    if body is None and torso is None:
        return None
    breath = roll = 0.0
    if body is not None:
        w, u = body
        breath = w * scale * 0.5 * (1.0 - math.cos(2.0 * math.pi * u / BREATH_S))
    if torso is not None:
        w, u = torso
        roll = w * scale * SHIFT_ROLL * math.sin(2.0 * math.pi * u / SHIFT_S)
    return breath * BREATH_RISE * arm, breath * BREATH_FORWARD * arm, breath * BREATH_HEAD, roll


def _weights(gaps: Gaps, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``_weight`` at many times at once (weight 0 where none)."""
    g0s, g1s = np.asarray(gaps[0]), np.asarray(gaps[1])
    k = np.searchsorted(g0s, times, side="right") - 1
    inside = k >= 0
    g0 = np.where(inside, g0s[np.maximum(k, 0)], 0.0)
    g1 = np.where(inside, g1s[np.maximum(k, 0)], 0.0)
    def ease(x: np.ndarray) -> np.ndarray:
        x = np.clip(x, 0.0, 1.0)
        return x * x * (3.0 - 2.0 * x)
    fade = np.where(times < g1, 1.0, 1.0 - ease((times - g1) / OUT_S))
    w = np.where(inside, ease((np.minimum(times, g1) - g0) / IN_S) * fade, 0.0)
    return w, times - g0


def idle_many(still: Stillness, times: np.ndarray, scale: float, arm: float) -> np.ndarray:
    """``idle_at`` at many times at once, (..., 4) (zeros where nothing idles)."""
    times = np.asarray(times, dtype=float)
    w, u = _weights(still.body, times)
    breath = w * scale * 0.5 * (1.0 - np.cos(2.0 * np.pi * u / BREATH_S))
    w, u = _weights(still.torso, times)
    roll = w * scale * SHIFT_ROLL * np.sin(2.0 * np.pi * u / SHIFT_S)
    return np.stack([breath * BREATH_RISE * arm, breath * BREATH_FORWARD * arm,
                     breath * BREATH_HEAD, roll], axis=-1)
