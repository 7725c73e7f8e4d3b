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

from live.motion import bezier

UP = np.array([0.0, 1.0, 0.0])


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
    """docs/DESIGN.md §4.3: L1 <= v_max * T / 3, a Bezier's end speed being 3 |P3 - P2| / T."""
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
    Also returns how each inner point is left (for a later chain to continue)."""
    ctrl, tan, rebound, is_break = _chains(np.asarray(points, dtype=float), times, shapes,
                                           intensity, out_dir, first, sp)
    if tan is None:
        return ctrl, ()
    return ctrl, InnerLeaves(is_break[:, 0], tan, rebound)


def chains_controls(points: np.ndarray, times: np.ndarray, shapes: np.ndarray,
                    intensity: np.ndarray, out_dir: np.ndarray, first: Leave,
                    sp: ShapeParams) -> np.ndarray:
    """``chain_controls`` for many chains of the same timing at once: points
    (..., n + 1, 3), controls (..., n, 4, 3), each chain's to the bit (the
    same elementwise arithmetic; the reach fit tries several heights in one
    call)."""
    return _chains(np.asarray(points, dtype=float), times, shapes, intensity, out_dir, first,
                   sp)[0]


def _chains(q: np.ndarray, times: np.ndarray, shapes: np.ndarray, intensity: np.ndarray,
            out_dir: np.ndarray, first: Leave, sp: ShapeParams
            ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Controls, inner tangents, rebounds and breaks of chains (..., n + 1, 3)."""
    n = q.shape[-2] - 1
    ctrl = np.empty(q.shape[:-2] + (n, 4, 3))
    ctrl[..., 0, :] = q[..., :-1, :]
    ctrl[..., 3, :] = q[..., 1:, :]
    chord = q[..., 1:, :] - q[..., :-1, :]
    chord_len = bezier.lengths(chord)
    # defaults: straight thirds (used at the last point and a straight start)
    ctrl[..., 1, :] = q[..., :-1, :] + chord / 3.0
    ctrl[..., 2, :] = q[..., 1:, :] - chord / 3.0
    if not first.is_straight():
        ctrl[..., 0, 1, :] = (q[..., 0, :] + first.tangent * chord_len[..., 0, None] / 3.0
                              + first.offset)
    if n < 2:
        return ctrl, None, np.zeros((0, 3)), np.zeros((0, 1), dtype=bool)
    prev, cur, nxt = q[..., :-2, :], q[..., 1:-1, :], q[..., 2:, :]
    len_in, len_out = chord_len[..., :-1], chord_len[..., 1:]
    # SMOOTH: collinear controls along the neighbours' tangent
    tan = bezier.unit(nxt - prev, fallback=bezier.unit(chord[..., 1:, :]))
    p2_smooth = cur - tan * (len_in / 3.0)[..., None]
    p1_smooth = cur + tan * (len_out / 3.0)[..., None]
    # BREAK: the V of Figure 6
    u = bezier.unit(chord[..., :-1, :])
    dur_in = np.diff(np.asarray(times, dtype=float))[:-1]
    l1 = l1_capped(sp.l1, sp.v_max, dur_in)
    a = np.clip(np.asarray(intensity, dtype=float)[1:-1] / 120.0, 0.0, 1.0)
    g1 = cur - u * l1[:, None]
    g2 = cur + UP * sp.l2
    p2_break = (1.0 - a)[:, None] * g1 + a[:, None] * g2
    w = p2_break - cur
    rebound = np.stack([np.asarray(out_dir, dtype=float)[1:-1] * np.abs(w[..., 0]),
                        w[..., 1], w[..., 2]], axis=-1) * sp.bounce
    p1_break = cur + rebound
    is_break = (np.asarray(shapes)[1:-1] == Shape.BREAK)[:, None]
    ctrl[..., :-1, 2, :] = np.where(is_break, p2_break, p2_smooth)
    ctrl[..., 1:, 1, :] = np.where(is_break, p1_break, p1_smooth)
    return ctrl, tan, rebound, is_break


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
