"""Timelines that the plan is sampled from: timed Bezier pieces for a hand,
timed extremes for an angle, and a Timeline that chains one part per segment.

Each part samples two ways with the same arithmetic: ``sample(times)`` on
numpy arrays for offline rendering, and ``sample_one(t)`` on plain floats for
the live path, where numpy's per-call overhead (about a microsecond, times the
~60 calls of a vectorised sample) would eat most of a frame's budget.

Before its first piece a part holds the first piece's start; after a piece
ends and until the next begins, it holds that piece's end.
"""
from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from live.motion import bezier
from live.motion.speed_profiles import arc_share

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
    _py: tuple[Any, ...] | None = field(init=False, repr=False, compare=False)
    _moving: list[tuple[float, float]] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.t0)
        t0 = np.asarray(self.t0, dtype=float).reshape(n)
        dur = np.maximum(np.asarray(self.dur, dtype=float).reshape(n), _MIN_DUR)
        ctrl = np.asarray(self.ctrl, dtype=float).reshape(n, 4, 3)
        prof = np.asarray(self.prof, dtype=float).reshape(n, 4)
        if n and np.any(np.diff(t0) < 0):
            raise ValueError("pieces must be in time order")
        arc, length = bezier.arc_table(ctrl) if n else (np.zeros((0, bezier.ARC_SAMPLES + 1)),
                                                        np.zeros(0))
        for name, value in (("t0", t0), ("dur", dur), ("ctrl", ctrl), ("prof", prof),
                            ("hold", np.asarray(self.hold, dtype=float).reshape(3)),
                            ("arc", arc), ("length", length)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_py", None)
        object.__setattr__(self, "_moving", None)

    def plain(self) -> tuple[Any, ...]:
        """The arrays as plain floats for ``sample_one``, made once: when the
        pieces join a Timeline (the worker's time, live), not for each of
        the planner's tries, which are only sampled with numpy."""
        py = self._py
        if py is None:
            n = len(self.t0)
            py = (self.t0.tolist(), self.dur.tolist(), self.ctrl.reshape(n, 12).tolist(),
                  self.prof.tolist(), self.arc.tolist(),
                  (self.ctrl[0, 0] if n else self.hold).tolist())
            object.__setattr__(self, "_py", py)
        return py

    def __len__(self) -> int:
        return len(self.t0)

    def moving(self) -> list[tuple[float, float]]:
        """(start, end) of each piece that goes somewhere (a still piece, the
        hold after a beat, does not), worked out once: the idle asks of every
        part at each re-plan (live/motion/idle.py)."""
        spans = self._moving
        if spans is None:
            if len(self):
                moves = np.any(np.abs(self.ctrl - self.ctrl[:, :1]) > MOVE_TOL, axis=(1, 2))
                a = self.t0[moves]
                spans = list(zip(a.tolist(), (a + self.dur[moves]).tolist(), strict=True))
            else:
                spans = []
            object.__setattr__(self, "_moving", spans)
        return spans

    @property
    def start(self) -> float:
        return float(self.t0[0]) if len(self) else -np.inf

    @property
    def end(self) -> float:
        return float(self.t0[-1] + self.dur[-1]) if len(self) else -np.inf

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Positions (..., 3) at ``times`` (...)."""
        times = np.asarray(times, dtype=float)
        if not len(self):
            return np.broadcast_to(self.hold, times.shape + (3,)).copy()
        return sample_pieces(self.t0, self.dur, self.ctrl, self.prof, self.arc, times)

    def sample_one(self, t: float) -> tuple[float, float, float]:
        """The position at one time, in plain floats (the live path)."""
        t0s, durs, ctrls, profs, arcs, first = self._py or self.plain()
        i = bisect_right(t0s, t) - 1
        if i < 0:
            return first[0], first[1], first[2]
        x = (t - t0s[i]) / durs[i]
        x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
        t1, s1, t2, s2 = profs[i]
        v = x
        for _ in range(bezier.NEWTON_STEPS):
            w = 1.0 - v
            f = 3.0 * w * w * v * t1 + 3.0 * w * v * v * t2 + v * v * v - x
            slope = 3.0 * (w * w * t1 + 2.0 * w * v * (t2 - t1) + v * v * (1.0 - t2))
            v = v - f / slope
            v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
        w = 1.0 - v
        sigma = 3.0 * w * w * v * s1 + 3.0 * w * v * v * s2 + v * v * v
        table = arcs[i]
        k = len(table) - 1
        j = bisect_right(table, sigma) - 1
        j = 0 if j < 0 else (k - 1 if j > k - 1 else j)
        lo, hi = table[j], table[j + 1]
        frac = (sigma - lo) / (hi - lo) if hi > lo else 0.0
        frac = 0.0 if frac < 0.0 else (1.0 if frac > 1.0 else frac)
        u = (j + frac) / k
        w = 1.0 - u
        b0, b1, b2, b3 = w * w * w, 3.0 * w * w * u, 3.0 * w * u * u, u * u * u
        c = ctrls[i]
        return (b0 * c[0] + b1 * c[3] + b2 * c[6] + b3 * c[9],
                b0 * c[1] + b1 * c[4] + b2 * c[7] + b3 * c[10],
                b0 * c[2] + b1 * c[5] + b2 * c[8] + b3 * c[11])


def sample_pieces(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                  arc: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``Pieces.sample`` on its arrays (at least one piece; ``arc`` from
    ``bezier.arc_table(ctrl)``): for a piece or two sampled once, without
    making a Pieces (its checks and plain-float copies)."""
    return sample_pieces_at(t0, dur, ctrl, prof, arc, np.searchsorted(t0, times, side="right") - 1,
                            times)


def sample_pieces_at(t0: np.ndarray, dur: np.ndarray, ctrl: np.ndarray, prof: np.ndarray,
                     arc: np.ndarray, idx: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``sample_pieces`` with each time's piece given (``idx``, -1 before the
    first): the same arithmetic, elementwise, so a batch of pieces sampled
    once each gives what each would alone."""
    before = idx < 0
    i = np.maximum(idx, 0)
    x = np.clip((times - t0[i]) / dur[i], 0.0, 1.0)
    x = np.where(before, 0.0, x)
    sigma = arc_share(prof[i], x)
    table = arc[i]
    k = table.shape[-1] - 1
    j = np.clip(np.sum(table <= sigma[..., None], axis=-1) - 1, 0, k - 1)
    lo = np.take_along_axis(table, j[..., None], axis=-1)[..., 0]
    hi = np.take_along_axis(table, j[..., None] + 1, axis=-1)[..., 0]
    frac = np.clip((sigma - lo) / np.where(hi > lo, hi - lo, 1.0), 0.0, 1.0)
    u = (j + frac) / k
    return bezier.point(ctrl[i], u)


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


def smoothstep(x: np.ndarray) -> np.ndarray:
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True, slots=True)
class Extremes:
    """An angle that eases (smoothstep) from one extreme to the next, so its
    velocity is zero at each extreme and its direction changes only there."""

    times: np.ndarray
    values: np.ndarray
    _py: tuple[list[float], list[float]] = field(init=False, repr=False, compare=False)
    _moving: list[tuple[float, float]] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float).reshape(-1)
        values = np.asarray(self.values, dtype=float).reshape(-1)
        if len(times) != len(values) or not len(times):
            raise ValueError("extremes need matching, non-empty times and values")
        if np.any(np.diff(times) < 0):
            raise ValueError("extremes must be in time order")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "_py", (times.tolist(), values.tolist()))
        object.__setattr__(self, "_moving", None)

    @property
    def start(self) -> float:
        return float(self.times[0])

    def moving(self) -> list[tuple[float, float]]:
        """(start, end) of each ease between two different extremes (holding
        one across a silence does not move), worked out once."""
        spans = self._moving
        if spans is None:
            moves = np.abs(np.diff(self.values)) > MOVE_TOL
            spans = list(zip(self.times[:-1][moves].tolist(), self.times[1:][moves].tolist(),
                             strict=True))
            object.__setattr__(self, "_moving", spans)
        return spans

    def sample(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        tt, vv = self.times, self.values
        i = np.clip(np.searchsorted(tt, times, side="right") - 1, 0, len(tt) - 1)
        j = np.minimum(i + 1, len(tt) - 1)
        span = tt[j] - tt[i]
        x = np.clip((times - tt[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
        return vv[i] + (vv[j] - vv[i]) * smoothstep(x)

    def sample_one(self, t: float) -> float:
        tt, vv = self._py
        i = bisect_right(tt, t) - 1
        if i < 0:
            return vv[0]
        if i >= len(tt) - 1:
            return vv[-1]
        span = tt[i + 1] - tt[i]
        x = (t - tt[i]) / span if span > 0 else 1.0
        x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
        return vv[i] + (vv[i + 1] - vv[i]) * (x * x * (3.0 - 2.0 * x))


class TimedPart(Protocol):
    """What a Timeline chains: Pieces (a hand) or Extremes (an angle)."""

    @property
    def start(self) -> float: ...

    def sample(self, times: np.ndarray) -> np.ndarray: ...

    def sample_one(self, t: float) -> Any: ...


@dataclass(frozen=True, slots=True)
class Timeline:
    """One part per planned segment; at time t the last part that has started
    rules (a later part supersedes the provisional tail of the one before)."""

    parts: tuple[TimedPart, ...]
    starts: tuple[float, ...] = field(init=False, repr=False)
    # the parts as one batch for ``sample`` (made on first use; False: mixed kinds)
    _batch: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "starts", tuple(p.start for p in self.parts))
        object.__setattr__(self, "_batch", None)
        for part in self.parts:
            _ready_to_sample_one(part)

    def appended(self, part: TimedPart) -> Timeline:
        _ready_to_sample_one(part)
        return self._made(self.parts + (part,), self.starts + (part.start,))

    @staticmethod
    def _made(parts: tuple[TimedPart, ...], starts: tuple[float, ...]) -> Timeline:
        """A Timeline whose starts are known (appending to a long live one
        must not ask every part again)."""
        out = object.__new__(Timeline)
        object.__setattr__(out, "parts", parts)
        object.__setattr__(out, "starts", starts)
        object.__setattr__(out, "_batch", None)
        return out

    def since(self, t: float) -> Timeline:
        """The parts still ruling at ``t`` or later (samples from ``t`` on unchanged)."""
        k = max(0, bisect_right(self.starts, t) - 1)
        return self if k == 0 else self._made(self.parts[k:], self.starts[k:])

    def part_at(self, t: float) -> TimedPart:
        return self.parts[max(0, bisect_right(self.starts, t) - 1)]

    def sample_one(self, t: float) -> Any:
        return self.part_at(t).sample_one(t)

    def sample(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=float)
        if len(self.parts) == 1:
            return np.array(self.parts[0].sample(times), dtype=float)
        which = np.maximum(np.searchsorted(np.asarray(self.starts), times, side="right") - 1, 0)
        # each part's times as one slice of a stable sort (not a mask per part:
        # a long song has hundreds of parts)
        flat_which = which.reshape(-1)
        order = np.argsort(flat_which, kind="stable")
        flat_times = times.reshape(-1)[order]
        cuts = np.searchsorted(flat_which[order], np.arange(len(self.parts) + 1))
        batch = self._batch
        if batch is None:
            batch = _batched(self.parts)
            object.__setattr__(self, "_batch", batch)
        if batch is not False:
            got = batch.sample(cuts, flat_times)
            out = np.empty(times.shape + got.shape[1:])
            out.reshape((-1,) + got.shape[1:])[order] = got
            return out
        first = self.parts[0].sample(times.reshape(-1)[:1])     # a value's shape: (3,) or ()
        out = np.empty(times.shape + first.shape[1:])
        flat_out = out.reshape((-1,) + first.shape[1:])
        for k in range(len(self.parts)):
            lo, hi = cuts[k], cuts[k + 1]
            if hi > lo:
                flat_out[order[lo:hi]] = self.parts[k].sample(flat_times[lo:hi])
        return out


def _ready_to_sample_one(part: TimedPart) -> None:
    """Pieces joining a timeline get their plain-float copy now, so the
    frame thread's first ``sample_one`` of them does not pay for it."""
    if isinstance(part, Pieces):
        part.plain()


def _located(firsts: Sequence[np.ndarray], offsets: np.ndarray, cuts: np.ndarray,
             times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For times grouped by part (part k's are ``times[cuts[k]:cuts[k + 1]]``):
    each time's part, that part's first index in the concatenated arrays, and
    the index there of the last entry of ``firsts[k]`` at or before the time
    (one before the part's first if none is)."""
    part = np.repeat(np.arange(len(firsts)), np.diff(cuts))
    idx = np.empty(len(times), dtype=np.intp)
    for k, starts in enumerate(firsts):
        lo, hi = cuts[k], cuts[k + 1]
        if hi > lo:
            idx[lo:hi] = np.searchsorted(starts, times[lo:hi], side="right") + (offsets[k] - 1)
        # (an empty part's times get its offset - 1: the caller fills them)
    return part, offsets[part], idx


@dataclass(frozen=True, slots=True)
class _PiecesBatch:
    """A Timeline's Pieces as one set of arrays, so all of its parts sample in
    one vectorised call: each time through its own part's pieces, with the
    arithmetic of ``sample_pieces_at``, so every value is what its part alone
    gives (a long render's parts are hundreds of small numpy calls otherwise)."""

    starts: tuple[np.ndarray, ...]
    offsets: np.ndarray
    counts: np.ndarray
    holds: np.ndarray
    t0: np.ndarray
    dur: np.ndarray
    ctrl: np.ndarray
    prof: np.ndarray
    arc: np.ndarray

    def sample(self, cuts: np.ndarray, times: np.ndarray) -> np.ndarray:
        part, first, idx = _located(self.starts, self.offsets, cuts, times)
        if len(self.t0) == 0:
            return self.holds[part].copy()
        empty = self.counts[part] == 0
        # before its part's first piece a time holds that piece's start: its
        # time share is 0, as sample_pieces_at gives it
        i = np.where(empty, 0, np.maximum(idx, first))
        at = np.where(idx < first, self.t0[i], times)
        out = sample_pieces_at(self.t0, self.dur, self.ctrl, self.prof, self.arc, i, at)
        if empty.any():
            out[empty] = self.holds[part[empty]]
        return out


@dataclass(frozen=True, slots=True)
class _ExtremesBatch:
    """A Timeline's Extremes as one pair of arrays (as _PiecesBatch; the
    arithmetic of ``Extremes.sample``)."""

    starts: tuple[np.ndarray, ...]
    offsets: np.ndarray
    counts: np.ndarray
    times: np.ndarray
    values: np.ndarray

    def sample(self, cuts: np.ndarray, times: np.ndarray) -> np.ndarray:
        part, first, idx = _located(self.starts, self.offsets, cuts, times)
        last = first + self.counts[part] - 1
        i = np.clip(idx, first, last)
        j = np.minimum(i + 1, last)
        tt, vv = self.times, self.values
        span = tt[j] - tt[i]
        x = np.clip((times - tt[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
        return vv[i] + (vv[j] - vv[i]) * smoothstep(x)


def _batched(parts: Sequence[TimedPart]) -> _PiecesBatch | _ExtremesBatch | bool:
    """The parts as one batch, or False if they are not all of one kind."""
    counts = np.array([len(p) if isinstance(p, Pieces) else len(p.times)
                       if isinstance(p, Extremes) else -1 for p in parts], dtype=np.intp)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
    if all(isinstance(p, Pieces) for p in parts):
        pieces = [p for p in parts if isinstance(p, Pieces)]
        return _PiecesBatch(tuple(p.t0 for p in pieces), offsets, counts,
                            np.array([p.hold for p in pieces]),
                            *(np.concatenate([getattr(p, name) for p in pieces])
                              for name in ("t0", "dur", "ctrl", "prof", "arc")))
    if all(isinstance(p, Extremes) for p in parts):
        extremes = [p for p in parts if isinstance(p, Extremes)]
        return _ExtremesBatch(tuple(p.times for p in extremes), offsets, counts,
                              np.concatenate([p.times for p in extremes]),
                              np.concatenate([p.values for p in extremes]))
    return False
