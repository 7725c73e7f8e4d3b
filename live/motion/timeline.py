"""Timelines that the plan is sampled from: timed Bezier pieces for a hand,
timed extremes for an angle, and a Timeline that chains one part per segment.

The records hold plain arrays; sampling is the kernels of
live/motion/sampling.py, one scalar function of one time per sampler, which
``sample(times)`` calls in a compiled loop over the times (offline) and
``sample_one(t)`` calls once (the live frame): the same code, so the live
frame is the offline render's frame by construction.

Before its first piece a part holds the first piece's start; after a piece
ends and until the next begins, it holds that piece's end.
"""
from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from live.motion import sampling

_MIN_DUR = 1e-6
MOVE_TOL = 1e-9      # m or rad: a part moving less than this holds (live and offline round differently)


@dataclass(frozen=True, slots=True)
class Pieces:
    """``n`` cubic pieces: piece i runs from t0[i] for dur[i] seconds along
    ctrl[i] (4, 3), timed by the speed profile prof[i] (t1, s1, t2, s2)."""

    t0: np.ndarray
    dur: np.ndarray
    ctrl: np.ndarray
    prof: np.ndarray
    hold: np.ndarray                       # (3,) where the hand is with no piece yet
    arc: np.ndarray = field(init=False, repr=False)
    length: np.ndarray = field(init=False, repr=False)
    # (start, end) of each piece that goes somewhere, worked out here: the idle
    # asks of every part of a plan as it is made (live/motion/idle.py)
    _moving: list[tuple[float, float]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.t0)
        t0 = np.ascontiguousarray(self.t0, dtype=float).reshape(n)
        dur = np.maximum(np.asarray(self.dur, dtype=float).reshape(n), _MIN_DUR)
        ctrl = np.ascontiguousarray(self.ctrl, dtype=float).reshape(n, 4, 3)
        prof = np.ascontiguousarray(self.prof, dtype=float).reshape(n, 4)
        if n and np.any(t0[1:] < t0[:-1]):
            raise ValueError("pieces must be in time order")
        arc, length = sampling.arc_tables(ctrl)
        if n:
            moves = np.any(np.abs(ctrl - ctrl[:, :1]) > MOVE_TOL, axis=(1, 2))
            a = t0[moves]
            spans = list(zip(a.tolist(), (a + dur[moves]).tolist(), strict=True))
        else:
            spans = []
        for name, value in (("t0", t0), ("dur", dur), ("ctrl", ctrl), ("prof", prof),
                            ("hold", np.ascontiguousarray(self.hold, dtype=float).reshape(3)),
                            ("arc", arc), ("length", length), ("_moving", spans)):
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return len(self.t0)

    def moving(self) -> list[tuple[float, float]]:
        """(start, end) of each piece that goes somewhere (a still piece, the
        hold after a beat, does not), worked out when the pieces are made."""
        return self._moving

    @property
    def start(self) -> float:
        return float(self.t0[0]) if len(self) else -np.inf

    @property
    def end(self) -> float:
        return float(self.t0[-1] + self.dur[-1]) if len(self) else -np.inf

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Positions (..., 3) at ``times`` (...)."""
        times = np.asarray(times, dtype=float)
        flat = np.ascontiguousarray(times.reshape(-1))
        return sampling.pieces_many(self.t0, self.dur, self.ctrl, self.prof, self.arc,
                                    self.hold, flat).reshape(times.shape + (3,))

    def sample_one(self, t: float) -> tuple[float, float, float]:
        """The position at one time (the same kernel as ``sample``)."""
        return sampling.pieces_one(self.t0, self.dur, self.ctrl, self.prof, self.arc,
                                   self.hold, float(t))


def make_pieces(t0: Sequence[float] | np.ndarray, t1: Sequence[float] | np.ndarray,
                ctrl: np.ndarray, prof: np.ndarray, hold: np.ndarray) -> Pieces:
    """Pieces from start and end times (zero-length pieces are dropped)."""
    start = np.asarray(t0, dtype=float)
    dur = np.asarray(t1, dtype=float) - start
    keep = dur > _MIN_DUR
    return Pieces(start[keep], dur[keep], np.asarray(ctrl)[keep], np.asarray(prof)[keep], hold)


def concat_pieces(parts: Sequence[Pieces], hold: np.ndarray) -> Pieces:
    parts = [p for p in parts if len(p)]
    if not parts:
        return Pieces(np.zeros(0), np.zeros(0), np.zeros((0, 4, 3)), np.zeros((0, 4)), hold)
    return Pieces(np.concatenate([p.t0 for p in parts]), np.concatenate([p.dur for p in parts]),
                  np.concatenate([p.ctrl for p in parts]), np.concatenate([p.prof for p in parts]),
                  hold)


@dataclass(frozen=True, slots=True)
class Extremes:
    """An angle that eases (smoothstep) from one extreme to the next, so its
    velocity is zero at each extreme and its direction changes only there."""

    times: np.ndarray
    values: np.ndarray
    _moving: list[tuple[float, float]] = field(init=False, repr=False, compare=False)   # see moving()

    def __post_init__(self) -> None:
        times = np.ascontiguousarray(self.times, dtype=float).reshape(-1)
        values = np.ascontiguousarray(self.values, dtype=float).reshape(-1)
        if len(times) != len(values) or not len(times):
            raise ValueError("extremes need matching, non-empty times and values")
        if np.any(times[1:] < times[:-1]):
            raise ValueError("extremes must be in time order")
        moves = np.abs(np.diff(values)) > MOVE_TOL
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "_moving", list(zip(times[:-1][moves].tolist(),
                                                     times[1:][moves].tolist(), strict=True)))

    @property
    def start(self) -> float:
        return float(self.times[0])

    def moving(self) -> list[tuple[float, float]]:
        """(start, end) of each ease between two different extremes (holding
        one across a silence does not move), worked out when they are made."""
        return self._moving

    def sample(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        flat = np.ascontiguousarray(times.reshape(-1))
        return sampling.extremes_many(self.times, self.values, flat).reshape(times.shape)

    def sample_one(self, t: float) -> float:
        return sampling.extremes_one(self.times, self.values, float(t))


class TimedPart(Protocol):
    """What a Timeline chains: Pieces (a hand) or Extremes (an angle)."""

    @property
    def start(self) -> float: ...

    def sample(self, times: np.ndarray) -> np.ndarray: ...

    def sample_one(self, t: float) -> Any: ...


@dataclass(frozen=True, slots=True)
class Timeline:
    """One part per planned segment; at time t the last part that has started
    rules (a later part supersedes the provisional tail of the one before).

    The parts are all Pieces (a hand) or all Extremes (an angle); ``line``
    holds them laid end to end, the arrays the kernels of
    live/motion/sampling.py read: for Pieces (starts, offsets, holds, t0,
    dur, ctrl, prof, arc), for Extremes (starts, offsets, times, values)."""

    parts: tuple[TimedPart, ...]
    starts: tuple[float, ...] = field(init=False, repr=False)
    line: tuple[Any, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError("a timeline needs at least one part")
        object.__setattr__(self, "starts", tuple(p.start for p in self.parts))
        object.__setattr__(self, "line", _laid(self.parts))

    @property
    def hand(self) -> bool:
        """Its parts are Pieces (else Extremes)."""
        return len(self.line) == len(_PIECES_LINE)

    def appended(self, part: TimedPart) -> Timeline:
        if isinstance(part, Pieces) != self.hand:
            raise ValueError("a timeline's parts are all Pieces or all Extremes")
        return self._made(self.parts + (part,), self.starts + (part.start,),
                          _joined_lines(self.line, _laid((part,))))

    @staticmethod
    def _made(parts: tuple[TimedPart, ...], starts: tuple[float, ...],
              line: tuple[Any, ...]) -> Timeline:
        """A Timeline whose starts and line are known (appending to a long
        live one must not lay out every part again)."""
        out = object.__new__(Timeline)
        object.__setattr__(out, "parts", parts)
        object.__setattr__(out, "starts", starts)
        object.__setattr__(out, "line", line)
        return out

    def since(self, t: float) -> Timeline:
        """The parts still ruling at ``t`` or later (samples from ``t`` on unchanged)."""
        k = max(0, bisect_right(self.starts, t) - 1)
        if k == 0:
            return self
        starts, offsets, *rows = self.line
        first = int(offsets[k])
        per_part = 1 if self.hand else 0              # a hand's holds are per part, not per row
        line = (starts[k:], offsets[k:] - first,
                *(a[k:] if m < per_part else a[first:] for m, a in enumerate(rows)))
        return self._made(self.parts[k:], self.starts[k:], tuple(line))

    def part_at(self, t: float) -> TimedPart:
        return self.parts[max(0, bisect_right(self.starts, t) - 1)]

    def sample_one(self, t: float) -> Any:
        if self.hand:
            return _LINE_KERNELS["pieces_line_point"](*self.line, float(t))
        return _LINE_KERNELS["extremes_line_value"](*self.line, float(t))

    def sample(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        flat = np.ascontiguousarray(times.reshape(-1))
        if self.hand:
            return _LINE_KERNELS["pieces_line_many"](*self.line, flat).reshape(times.shape + (3,))
        return _LINE_KERNELS["extremes_line_many"](*self.line, flat).reshape(times.shape)


# the line kernels, called with a line's arrays spread (their arity is the line's)
_LINE_KERNELS: dict[str, Callable[..., Any]] = {
    name: getattr(sampling, name) for name in
    ("pieces_line_point", "extremes_line_value", "pieces_line_many", "extremes_line_many")}
_PIECES_LINE = ("starts", "offsets", "holds", "t0", "dur", "ctrl", "prof", "arc")


def _laid(parts: Sequence[TimedPart]) -> tuple[Any, ...]:
    """The parts' arrays laid end to end (see Timeline)."""
    starts = np.array([p.start for p in parts], dtype=float)
    if all(isinstance(p, Pieces) for p in parts):
        pieces = [p for p in parts if isinstance(p, Pieces)]
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in pieces])]).astype(np.int64)
        holds = np.array([p.hold for p in pieces], dtype=float).reshape(-1, 3)
        return (starts, offsets, holds,
                *(np.concatenate([getattr(p, name) for p in pieces])
                  for name in _PIECES_LINE[3:]))
    if all(isinstance(p, Extremes) for p in parts):
        extremes = [p for p in parts if isinstance(p, Extremes)]
        offsets = np.concatenate([[0], np.cumsum([len(p.times) for p in extremes])]
                                 ).astype(np.int64)
        return (starts, offsets, np.concatenate([p.times for p in extremes]),
                np.concatenate([p.values for p in extremes]))
    raise ValueError("a timeline's parts are all Pieces or all Extremes")


def _joined_lines(a: tuple[Any, ...], b: tuple[Any, ...]) -> tuple[Any, ...]:
    """Line ``b`` laid after line ``a``."""
    starts = np.concatenate([a[0], b[0]])
    offsets = np.concatenate([a[1], b[1][1:] + a[1][-1]])
    return (starts, offsets, *(np.concatenate([x, y]) for x, y in zip(a[2:], b[2:], strict=True)))
