"""Production segmentation (docs/DESIGN.md §3.1): a prefix DP over note boundaries.

``best[j] = min over feasible i of best[i] + w(i, j)`` where ``w`` is a
segment's time-weighted cost. The costs of every segment of 1..max_notes notes
are computed for all end points at once with numpy (prefix sums and running
min/max), then the recurrence runs in a tight loop: O(n * max_notes).
The paper's O(n^3) interval DP is kept in ``live.segmentation.reference`` as the reference.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from operator import add
from typing import Any

import numpy as np
import numpy.typing as npt

from live.midi.notes import Note
from live.segmentation.objective import SegmentParams, segment_terms, time_weight, weighted


@dataclass(frozen=True, slots=True)
class Segment:
    """Notes ``start`` .. ``end - 1`` (indices into the piece's notes)."""

    start: int
    end: int
    cost: float                                # f(s) * max(D, D*/2) / D*
    terms: tuple[float, float, float, float]   # f1..f4
    notes: tuple[Note, ...] = field(default=(), compare=False, repr=False)

    @property
    def start_s(self) -> float:
        return self.notes[0].onset_s

    @property
    def end_s(self) -> float:
        """When the segment's last note stops sounding."""
        return self.notes[-1].end_s

    @property
    def duration(self) -> float:
        return sum(n.duration for n in self.notes)

    def as_json(self) -> dict[str, Any]:
        return {
            "start": self.start,
            "end": self.end,
            "cost": round(self.cost, 9),
            "terms": [round(t, 9) for t in self.terms],
        }


def make_segment(notes: Sequence[Note], start: int, end: int, params: SegmentParams,
                 offset: int = 0) -> Segment:
    """The Segment of ``notes[start:end]``; ``offset`` shifts the stored indices."""
    part = tuple(notes[start:end])
    terms = segment_terms(part, params)
    cost = weighted(terms, params) * time_weight(sum(n.duration for n in part), params)
    return Segment(start + offset, end + offset, cost, terms, part)


def segments_from_boundaries(notes: Sequence[Note], bounds: Sequence[int],
                             params: SegmentParams) -> tuple[Segment, ...]:
    return tuple(make_segment(notes, a, b, params) for a, b in pairwise(bounds))


CHUNK = 4096  # ends per block of the cost table: keeps the working set in cache


@dataclass(frozen=True, slots=True)
class _Features:
    """Per-note arrays the cost table is computed from (prefix sums for O(1) windows)."""

    cum_d: np.ndarray
    cum_b: np.ndarray
    cum_p: np.ndarray
    lo_p: np.ndarray      # pitch, +inf at rests (for running minima)
    hi_p: np.ndarray      # pitch, -inf at rests
    f1: np.ndarray        # 0 where the note is a beat or a rest


def _features(notes: Sequence[Note]) -> _Features:
    n = len(notes)
    dur = np.fromiter((x.duration for x in notes), float, n)
    beat = np.fromiter((x.is_beat for x in notes), float, n)
    pitched = np.fromiter((x.pitch is not None for x in notes), bool, n)
    pitch = np.fromiter((x.pitch if x.pitch is not None else 0 for x in notes), float, n)
    ends_ok = np.fromiter((x.is_beat or x.is_rest for x in notes), bool, n)
    return _Features(
        cum_d=np.concatenate(([0.0], np.cumsum(dur))),
        cum_b=np.concatenate(([0.0], np.cumsum(beat))),
        cum_p=np.concatenate(([0], np.cumsum(pitched))),
        lo_p=np.where(pitched, pitch, np.inf),
        hi_p=np.where(pitched, pitch, -np.inf),
        f1=np.where(ends_ok, 0.0, 1.0),
    )


def _table_block(feat: _Features, params: SegmentParams, first: int, last: int) -> np.ndarray:
    """Rows ``first..last`` (segment ends, exclusive indices) of the cost table:
    ``W[row, k-1]`` is the cost of the k notes ending before that end, inf if
    infeasible or starting before note 0."""
    kmax = max(1, params.max_notes)
    w1, w2, w3, w4 = params.weights
    ideal_r, ideal_d = params.ideal_pitch_range, params.ideal_duration
    rho = params.rho_ref or 0.0
    ends = np.arange(first, last + 1)
    block = np.full((ends.size, kmax), np.inf)
    run_lo = np.full(ends.size, np.inf)
    run_hi = np.full(ends.size, -np.inf)
    f1 = feat.f1[ends - 1]
    for k in range(1, kmax + 1):
        starts = ends - k
        valid = starts >= 0
        if not valid.any():
            break
        s = np.where(valid, starts, 0)
        run_lo = np.minimum(run_lo, feat.lo_p[s])
        run_hi = np.maximum(run_hi, feat.hi_p[s])
        d = feat.cum_d[ends] - feat.cum_d[s]
        b = feat.cum_b[ends] - feat.cum_b[s]
        count = feat.cum_p[ends] - feat.cum_p[s]
        prange = np.where(count >= 2, run_hi - run_lo, 0.0)
        f2 = np.minimum(1.0, np.abs(prange - ideal_r) / ideal_r)
        f3: npt.NDArray[np.float64] | float
        if rho > 0:
            safe_d = np.where(d > 0, d, 1.0)
            f3 = np.where(d > 0, np.minimum(1.0, np.abs(b / safe_d - rho) / rho), 1.0)
        else:
            f3 = 0.0
        f4 = np.minimum(1.0, np.abs(d - ideal_d) / ideal_d)
        cost = (w1 * f1 + w2 * f2 + w3 * f3 + w4 * f4) * np.maximum(d, ideal_d / 2) / ideal_d
        ok = valid
        if k > 1:
            ok = ok & (k >= params.min_notes) & (k <= params.max_notes) & (d <= params.max_duration)
        block[:, k - 1] = np.where(ok, cost, np.inf)
    return block


def cost_table(notes: Sequence[Note], params: SegmentParams) -> np.ndarray:
    """The whole cost table, shape (n + 1, max_notes); row 0 is unused (inf)."""
    n = len(notes)
    table = np.full((n + 1, max(1, params.max_notes)), np.inf)
    if n:
        table[1:] = _table_block(_features(notes), params, 1, n)
    return table


def best_boundaries(notes: Sequence[Note], params: SegmentParams) -> tuple[list[int], float]:
    """Run the prefix recurrence block by block; boundaries include 0 and n."""
    n = len(notes)
    kmax = max(1, params.max_notes)
    feat = _features(notes)
    back = [0] * (n + 1)
    recent = [0.0]                 # best[j-1], best[j-2], ... (at most kmax)
    j = 0
    for first in range(1, n + 1, CHUNK):
        rows = _table_block(feat, params, first, min(n, first + CHUNK - 1)).tolist()
        for row in rows:
            j += 1
            vals = list(map(add, recent, row))   # best[j-k] + W[j, k-1]
            m = min(vals)
            back[j] = j - 1 - vals.index(m)
            recent.insert(0, m)
            if len(recent) > kmax:
                recent.pop()
    bounds = [n]
    while bounds[-1] > 0:
        bounds.append(back[bounds[-1]])
    bounds.reverse()
    return bounds, (recent[0] if n else 0.0)


def segment_notes(notes: Sequence[Note], params: SegmentParams) -> tuple[Segment, ...]:
    """The optimal segmentation of ``notes`` (rho_ref from the piece unless set)."""
    if not notes:
        return ()
    params = params.for_notes(notes)
    bounds, _ = best_boundaries(notes, params)
    return segments_from_boundaries(notes, bounds, params)


def total_cost(segments: Sequence[Segment]) -> float:
    return sum(s.cost for s in segments)
