"""The online segmenter (docs/DESIGN.md §3.2): the prefix DP run as notes arrive.

The DP covers only the notes after the last committed boundary. Each new note
costs O(max_notes): the segments ending at it are scored by extending running
features backwards. Boundaries are committed

(a) exactly, when the best paths of the last ``max_notes`` nodes all pass
    through one boundary: every future optimum passes through it too, since a
    path to a later node must touch one of those nodes;
(b) by force, when the render clock reaches the start of the uncommitted notes
    and their first segment must be planned: the first segment of the current
    best path is taken.

With a fixed ``rho_ref`` and no forced commits the result equals the offline
optimum. Live, ``rho_ref=None`` means a running estimate over the notes seen.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import pairwise

from live.midi.notes import Note
from live.segmentation.dp import Segment, make_segment
from live.segmentation.objective import SegmentParams


@dataclass(slots=True)
class OnlineStats:
    notes: int = 0
    exact_commits: int = 0
    forced_commits: int = 0       # rule (b) while notes were still coming
    rest_commits: int = 0         # rule (b) with the input silent: as good as a flush
    window_max: int = 0


@dataclass(slots=True)
class OnlineSegmenter:
    params: SegmentParams
    stats: OnlineStats = field(default_factory=OnlineStats)
    _window: list[Note] = field(default_factory=list)   # notes after the committed boundary
    _best: list[float] = field(default_factory=lambda: [0.0])
    _back: list[int] = field(default_factory=lambda: [0])
    _base: int = 0                                 # global index of _window[0]
    _beats_seen: int = 0
    _duration_seen: float = 0.0

    @property
    def committed(self) -> int:
        """Global index of the first note not yet in a committed segment."""
        return self._base

    @property
    def pending(self) -> tuple[Note, ...]:
        return tuple(self._window)

    def set_params(self, params: SegmentParams) -> None:
        """New weights and limits for what is not committed yet."""
        self.params = params
        self._rebuild()

    def _rho(self) -> float:
        if self.params.rho_ref is not None:
            return self.params.rho_ref
        return self._beats_seen / self._duration_seen if self._duration_seen > 0 else 0.0

    def push(self, note: Note) -> list[Segment]:
        """Add the next final note; return the segments committed by rule (a)."""
        self.stats.notes += 1
        self._beats_seen += note.is_beat
        self._duration_seen += note.duration
        self._window.append(note)
        self._extend(len(self._window))
        self.stats.window_max = max(self.stats.window_max, len(self._window))
        return self._commit_exact()

    def _extend(self, j: int) -> None:
        """best[j] for window node j (the first j window notes).

        The hot loop of live input (every note, and every node again after a
        forced commit): ``feasible``, ``terms_of``, ``weighted`` and
        ``time_weight`` of objective.py written out, the same operations in the
        same order, so the values are those functions' to the last bit
        (tests/test_online.py holds it to the offline DP)."""
        params = self.params
        window = self._window
        best = self._best
        kmax = params.max_notes if params.max_notes > 0 else 1
        last = window[j - 1]
        f1 = 0.0 if last.is_beat or last.is_rest else 1.0
        rho = self._rho()
        w1, w2, w3, w4 = params.weights
        ideal_range = params.ideal_pitch_range
        ideal = params.ideal_duration
        half_ideal = ideal / 2
        min_notes, max_notes, max_duration = params.min_notes, params.max_notes, params.max_duration
        duration = 0.0
        beats = 0
        pitched = 0
        lo = float("inf")
        hi = float("-inf")
        best_value = float("inf")
        best_i = j - 1
        for m in range(1, min(kmax, j) + 1):
            note = window[j - m]
            duration += note.duration
            beats += note.is_beat
            if note.pitch is not None:
                pitched += 1
                p = note.pitch
                if p < lo:
                    lo = p
                if p > hi:
                    hi = p
            if m != 1 and not (min_notes <= m <= max_notes and duration <= max_duration):
                if duration > max_duration and m >= min_notes:
                    break  # longer segments only get longer
                continue
            f2 = min(1.0, abs((hi - lo if pitched >= 2 else 0.0) - ideal_range) / ideal_range)
            if rho <= 0:
                f3 = 0.0
            elif duration <= 0:
                f3 = 1.0
            else:
                f3 = min(1.0, abs(beats / duration - rho) / rho)
            f4 = min(1.0, abs(duration - ideal) / ideal)
            value = best[j - m] + (w1 * f1 + w2 * f2 + w3 * f3 + w4 * f4) * (
                max(duration, half_ideal) / ideal)
            if value < best_value:
                best_value, best_i = value, j - m
        if j < len(best):
            best[j], self._back[j] = best_value, best_i
        else:
            best.append(best_value)
            self._back.append(best_i)

    def _rebuild(self) -> None:
        self._best = [0.0]
        self._back = [0]
        for j in range(1, len(self._window) + 1):
            self._extend(j)

    def _commit_exact(self) -> list[Segment]:
        n = len(self._window)
        kmax = self.params.max_notes if self.params.max_notes > 0 else 1
        if n < kmax:
            return []
        back = self._back
        common = n
        for node in range(n - 1, n - kmax, -1):
            x = node
            while common != x:  # meet in the tree of back-pointers (parents are smaller)
                if common > x:
                    common = back[common]
                else:
                    x = back[x]
        if common <= 0:
            return []
        self.stats.exact_commits += 1
        return self._commit_through(common)

    def _commit_through(self, node: int) -> list[Segment]:
        """Commit the best path from the window start to window node ``node``."""
        bounds = [node]
        while bounds[-1] > 0:
            bounds.append(self._back[bounds[-1]])
        bounds.reverse()
        segments = [self._segment(a, b) for a, b in pairwise(bounds)]
        self._drop(node)
        return segments

    def _segment(self, a: int, b: int) -> Segment:
        params = replace(self.params, rho_ref=self._rho())
        return make_segment(self._window, a, b, params, offset=self._base)

    def _drop(self, node: int) -> None:
        offset = self._best[node]
        del self._window[:node]
        self._base += node
        self._best = [v - offset for v in self._best[node:]]
        self._back = [max(0, i - node) for i in self._back[node:]]

    def force(self, until_s: float, at_rest: bool = False) -> list[Segment]:
        """Rule (b): commit first segments of the best path while they start by
        ``until_s``. ``at_rest``: the input is silent, so the newest note ends
        the music known and its best path is followed (as ``flush`` would)."""
        out: list[Segment] = []
        while self._window and self._window[0].onset_s <= until_s:
            out.append(self.commit_first(at_rest))
        return out

    def commit_first(self, at_rest: bool = False) -> Segment:
        """Rule (b) once: commit the first segment of the pending notes now."""
        node = self._first_boundary(len(self._window)) if at_rest else self._forced_boundary()
        segment = self._segment(0, node)
        self._drop(node)
        self._rebuild()  # the new start was not on every remaining path
        if at_rest:
            self.stats.rest_commits += 1
        else:
            self.stats.forced_commits += 1
        return segment

    def _forced_boundary(self) -> int:
        """Where a forced first segment ends. The newest note is an arbitrary
        place to end a path (often mid-phrase), so the path followed is the one
        to the recent node that is cheapest against the window's average cost
        per sixteenth: a natural phrase end. On the pieces in tests/data this
        halves the cost gap to offline at look-aheads of 2-8 s."""
        window = self._window
        n = len(window)
        kmax = self.params.max_notes if self.params.max_notes > 0 else 1
        elapsed = [0.0]
        for note in window:
            elapsed.append(elapsed[-1] + note.duration)
        rate = self._best[n] / elapsed[n] if elapsed[n] > 0 else 0.0
        best = self._best
        node = min(range(max(1, n - kmax + 1), n + 1),
                   key=lambda j: best[j] - rate * elapsed[j])
        return self._first_boundary(node)

    def _first_boundary(self, node: int) -> int:
        """The end of the first segment on the best path to window node ``node``."""
        while self._back[node] > 0:
            node = self._back[node]
        return node

    def flush(self) -> list[Segment]:
        """End of input: commit the best path through all remaining notes."""
        if not self._window:
            return []
        return self._commit_through(len(self._window))


def arrival_s(note: Note, beat_window_s: float) -> float:
    """When a live tracker hands ``note`` over: ended, and its beat window passed."""
    return max(note.end_s, note.onset_s + beat_window_s)


def simulate_online(notes: list[Note] | tuple[Note, ...], params: SegmentParams,
                    lookahead_s: float, beat_window_s: float = 0.04
                    ) -> tuple[list[Segment], OnlineStats]:
    """Replay ``notes`` as a live run with look-ahead ``lookahead_s`` would see them:
    each note arrives when final, the render clock runs ``lookahead_s`` behind
    and forces a commit whenever it reaches the uncommitted notes."""
    segmenter = OnlineSegmenter(params)
    out: list[Segment] = []
    for note in notes:
        out += segmenter.force(arrival_s(note, beat_window_s) - lookahead_s)
        out += segmenter.push(note)
    out += segmenter.flush()
    return out, segmenter.stats
