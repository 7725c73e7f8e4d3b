"""Reference segmentations, kept for tests and the benchmark (docs/DESIGN.md §3.1).

``interval_dp`` is the paper's Figure 2: a table ``T[i][j]`` over every interval,
filled by increasing length, the split value ``T[i][mid] + T[mid][j]``
(time-weighted costs add: the paper's "normalize"). O(n^3).
``brute_force`` enumerates every segmentation (small n only).
"""
from __future__ import annotations

import itertools
from collections.abc import Sequence
from itertools import pairwise

from live.midi.notes import Note
from live.segmentation.objective import SegmentParams, feasible, segment_cost

INF = float("inf")


def direct_costs(notes: Sequence[Note], params: SegmentParams) -> list[list[float]]:
    """C[i][j]: the cost of notes[i:j] as one segment, inf where infeasible."""
    n = len(notes)
    table = [[INF] * (n + 1) for _ in range(n + 1)]
    for i in range(n):
        duration = 0.0
        for j in range(i + 1, n + 1):
            duration += notes[j - 1].duration
            if feasible(j - i, duration, params):
                table[i][j] = segment_cost(notes[i:j], params)
            elif j - i > params.max_notes:
                break
    return table


def interval_dp(notes: Sequence[Note], params: SegmentParams) -> tuple[list[int], float]:
    """Figure 2. Returns the boundaries (0 .. n) and the optimal total cost."""
    params = params.for_notes(notes)
    n = len(notes)
    if n == 0:
        return [0], 0.0
    table = direct_costs(notes, params)
    split = [[-1] * (n + 1) for _ in range(n + 1)]
    for length in range(2, n + 1):
        for i in range(0, n - length + 1):
            j = i + length
            row_i = table[i]
            best = row_i[j]
            best_mid = -1
            for mid in range(i + 1, j):
                value = row_i[mid] + table[mid][j]
                if value <= best:
                    best, best_mid = value, mid
            row_i[j] = best
            split[i][j] = best_mid
    bounds: list[int] = []

    def collect(i: int, j: int) -> None:
        mid = split[i][j]
        if mid < 0:
            bounds.append(i)
            return
        collect(i, mid)
        collect(mid, j)

    collect(0, n)
    bounds.append(n)
    return bounds, table[0][n]


def brute_force(notes: Sequence[Note], params: SegmentParams) -> float:
    """The optimal cost by trying all 2^(n-1) segmentations."""
    params = params.for_notes(notes)
    n = len(notes)
    if n == 0:
        return 0.0
    best = INF
    for cuts in itertools.product((False, True), repeat=n - 1):
        bounds = [0] + [k + 1 for k, cut in enumerate(cuts) if cut] + [n]
        total = 0.0
        for a, b in pairwise(bounds):
            if not feasible(b - a, sum(x.duration for x in notes[a:b]), params):
                total = INF
                break
            total += segment_cost(notes[a:b], params)
        best = min(best, total)
    return best
