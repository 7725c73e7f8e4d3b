"""Control points of the right hand's C0 chain of cubic Beziers (paper
Figures 5 and 6, docs/DESIGN.md §4.3).

A chain is points Q_0 .. Q_n with one piece between each consecutive pair.
At each inner point (a keyframe, Figure 5's P0) the piece arriving gets the
control P2 and the piece leaving gets P1:

- SMOOTH (a regular note): P2, P0, P1 on the tangent (Q_next - Q_prev)
  normalised, each a third of its piece's chord from P0: the joint is C1 in
  direction (G1).
- BREAK (a beat, a rest, or the turn where a sweep reverses): with u the
  arriving chord's direction, G1 = P0 - L1 u, G2 = P0 + L2 up and
  P2 = (1 - a) G1 + a G2, a = intensity / 120, L1 capped so the arrival speed
  3 |P0 - P2| / T stays under v_max. P1 = P0 + bounce * r, r the offset P2 - P0
  mirrored across the vertical through P0 so that it points onward in the
  leaving sweep direction: the hand drops into the beat and rebounds.

The last point is the sweep's end, reached straight. The first point is the
hand's position when the segment takes over; its leaving control continues
what the previous segment started (a tangent, or a rebound offset).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import overload

import numpy as np

from live.motion import bezier, fits


class Shape(IntEnum):
    SMOOTH = 0
    BREAK = 1


@dataclass(frozen=True, slots=True)
class Leave:
    """How a chain leaves its first point: P1 = Q0 + tangent * |chord| / 3 +
    offset; both zero means straight along the chord."""

    tangent: np.ndarray
    offset: np.ndarray

    @staticmethod
    def straight() -> Leave:
        return Leave(np.zeros(3), np.zeros(3))

    def is_straight(self) -> bool:
        return not (np.any(self.tangent) or np.any(self.offset))


@dataclass(frozen=True, slots=True)
class ShapeParams:
    """The trajectory's shape params in metres (already times the arm length)."""

    l1: float
    l2: float
    bounce: float
    v_max: float               # m/s


def l1_capped(l1: float, v_max: float, dur: np.ndarray) -> np.ndarray:
    """docs/DESIGN.md §4.3: L1 <= v_max * T / 3, a Bezier's end speed being
    3 |P3 - P2| / T (the chain's kernel caps each piece's L1 so)."""
    return np.minimum(l1, v_max * np.asarray(dur, dtype=float) / 3.0)


class InnerLeaves(Sequence[Leave]):
    """How each inner point of a chain is left, made only for the points asked
    about (the planner's fits build many chains and keep one point's)."""

    __slots__ = ("_is_break", "_tangent", "_rebound")

    def __init__(self, is_break: np.ndarray, tangent: np.ndarray, rebound: np.ndarray) -> None:
        self._is_break, self._tangent, self._rebound = is_break, tangent, rebound

    def __len__(self) -> int:
        return len(self._is_break)

    @overload
    def __getitem__(self, k: int) -> Leave: ...

    @overload
    def __getitem__(self, k: slice) -> Sequence[Leave]: ...

    def __getitem__(self, k: int | slice) -> Leave | Sequence[Leave]:
        if isinstance(k, slice):
            return [self[i] for i in range(len(self))[k]]
        if not -len(self) <= k < len(self):
            raise IndexError(k)
        zero = np.zeros(3)
        if self._is_break[k]:
            return Leave(zero, self._rebound[k])
        return Leave(self._tangent[k], zero)


def chain_controls(points: np.ndarray, times: np.ndarray, shapes: np.ndarray,
                   intensity: np.ndarray, out_dir: np.ndarray, first: Leave,
                   sp: ShapeParams) -> tuple[np.ndarray, Sequence[Leave]]:
    """Controls (n, 4, 3) for the chain ``points`` (n + 1, 3) at ``times``;
    ``shapes``, ``intensity`` and ``out_dir`` (the sweep direction leaving
    each point, +-1) are per point (only inner points' values are used).
    Also returns how each inner point is left (for a later chain to continue).
    The kernel is ``fits.chain_into``."""
    q = np.ascontiguousarray(points, dtype=float)
    n = len(q) - 1
    inner = max(n - 1, 0)
    ctrl = np.empty((n, 4, 3))
    tan, rebound = np.empty((inner, 3)), np.empty((inner, 3))
    is_break = np.empty(inner, dtype=bool)
    fits.chain_into(q, np.asarray(times, dtype=float), np.asarray(shapes, dtype=np.int64),
                    np.asarray(intensity, dtype=float), np.asarray(out_dir, dtype=float),
                    np.asarray(first.tangent, dtype=float), np.asarray(first.offset, dtype=float),
                    sp.l1, sp.l2, sp.bounce, sp.v_max, ctrl, tan, rebound, is_break)
    if n < 2:
        return ctrl, ()
    return ctrl, InnerLeaves(is_break, tan, rebound)


def shrink_toward_chords(ctrl: np.ndarray, mask: np.ndarray, g: float) -> np.ndarray:
    """Inner controls of the masked pieces pulled toward their ends by ``g``
    (0: straight pieces, which stay in any convex region their ends are in)."""
    out = np.array(ctrl, dtype=float)
    m = np.asarray(mask, dtype=bool)
    out[m, 1] = out[m, 0] + g * (out[m, 1] - out[m, 0])
    out[m, 2] = out[m, 3] + g * (out[m, 2] - out[m, 3])
    return out


def turn_angle(ctrl: np.ndarray) -> np.ndarray:
    """Angle (radians) between the arriving and leaving tangents at each joint
    of a chain's pieces (n, 4, 3): 0 for a C1 joint."""
    arrive = bezier.unit(ctrl[:-1, 3] - ctrl[:-1, 2])
    leave = bezier.unit(ctrl[1:, 1] - ctrl[1:, 0])
    return np.arccos(np.clip(np.sum(arrive * leave, axis=-1), -1.0, 1.0))
