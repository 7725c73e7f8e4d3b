"""The player's own tempo, from onsets as they arrive (no MIDI clock, no --bpm).

Method: a histogram of inter-onset intervals over all pairs of recent onsets
(an autocorrelation of the onset train), scored as a comb with a log-Gaussian
tempo prior, in the manner of Ellis (2007, "Beat tracking by dynamic
programming", its tempo estimate) and Klapuri; not BeatRoot's agents (Dixon
2001). Why: the input here is symbolic, every onset exact, so what the
estimate needs is the period that explains the most intervals, not onset
detection; an IOI histogram gives it in a few hundred array operations per
onset with no state beyond the onsets themselves (a pure function of a
tuple, as the house style wants), follows accelerando and ritardando by
weighting recent onsets (half-life ``HALF_LIFE_S``), and its octave errors
are decided in one place, by the prior and a comb over the period's double
and quadruple, rather than spread over competing agents whose hypotheses
BeatRoot keeps and prunes. A BeatRoot-style tracker would add a beat phase,
which nothing here needs: durations in sixteenths, long notes, the DP's f4,
metre silence and the reactive coast all take only the period.

    heard(state, t, rhythm)   one onset (of the rhythm part, or the melody)
    estimate(state, now)      TempoEstimate(bpm, confidence) or None

The beat is looked for in the rhythm part where it has played recently, else
in the melody. Compound metre (an adjacent interval of a third of the beat
far more common than of two thirds or a half: a jig's eighths under its
dotted-quarter beat) makes the quarter two thirds of the beat, since
``tempo_bpm`` is in quarters. Known limit: a melody of sixteenths at a slow
quarter (below about 85 bpm) looks exactly like eighths at twice that
tempo, and the prior, centred at ``PRIOR_BEAT_S``, takes the faster;
``--tempo BPM`` is the answer there (docs/DESIGN.md §1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WINDOW_S = 8.0           # onsets older than this take no part
HALF_LIFE_S = 4.0        # an onset's weight halves over this (an accelerando is followed)
MAX_ONSETS = 64          # per part, the most recent kept
MIN_ONSETS = 4           # fewer in the window: no estimate
MIN_RHYTHM = 4           # the rhythm part's onsets in the window for it to give the beat
MIN_LAG_S, MAX_LAG_S = 0.15, 2.0   # beat periods looked at (400 to 30 bpm)
BINS = 240               # log-spaced lag bins between them (1.1 % apart)
SMOOTH = 2.0             # the histogram's Gaussian smoothing, in bins (a player's timing)
PRIOR_BEAT_S = 0.6       # the prior's centre (100 bpm) ...
PRIOR_OCTAVES = 1.0      # ... and its width, in octaves
COMB = ((2.0, 1.0), (4.0, 0.5))   # a beat is also supported by intervals of 2 and 4 beats
REFINE = 0.04            # intervals within 4 % of k beats refine the period
ONSET_GAP_S = 0.04       # intervals shorter than this are one chord

_EDGES = np.exp(np.linspace(math.log(MIN_LAG_S / 4.0), math.log(MAX_LAG_S * 4.0), 4 * BINS))
_STEP = math.log(_EDGES[1] / _EDGES[0])
_KERNEL = np.exp(-0.5 * (np.arange(-4, 5) / SMOOTH) ** 2)


@dataclass(frozen=True, slots=True)
class TempoEstimate:
    bpm: float            # quarters per minute
    confidence: float     # 0-1: the share of recent intervals the beat explains, fewer onsets less
    at_s: float           # when it was made (input time)
    source: str           # "rhythm" or "melody": whose onsets gave the beat


@dataclass(frozen=True, slots=True)
class TempoState:
    melody: tuple[float, ...] = ()
    rhythm: tuple[float, ...] = ()


def heard(state: TempoState, t: float, rhythm: bool = False) -> TempoState:
    """``state`` with one more onset at ``t`` (chords: one onset)."""
    part = state.rhythm if rhythm else state.melody
    if part and t - part[-1] < ONSET_GAP_S:
        return state
    part = (*part[-(MAX_ONSETS - 1):], t)
    return TempoState(state.melody, part) if rhythm else TempoState(part, state.rhythm)


def _recent(onsets: tuple[float, ...], now: float) -> np.ndarray:
    a = np.asarray(onsets, dtype=float)
    return a[(a > now - WINDOW_S) & (a <= now)]


def _pairs(onsets: np.ndarray, now: float) -> tuple[np.ndarray, np.ndarray]:
    """Every interval between recent onsets and its weight (recent ones weigh more)."""
    w = np.exp2(-(now - onsets) / HALF_LIFE_S)
    i, j = np.triu_indices(len(onsets), 1)
    lag = onsets[j] - onsets[i]
    keep = lag >= ONSET_GAP_S
    return lag[keep], (w[i] * w[j])[keep]


def _histogram(lag: np.ndarray, weight: np.ndarray) -> np.ndarray:
    index = np.floor(np.log(lag / _EDGES[0]) / _STEP).astype(int)
    keep = (index >= 0) & (index < len(_EDGES))
    h = np.bincount(index[keep], weights=weight[keep], minlength=len(_EDGES))
    return np.convolve(h, _KERNEL, mode="same")


def tatum(intervals: np.ndarray) -> float:
    """The music's shortest common interval: the smallest that, within 10 %,
    is a fifth or more of the intervals (else their median)."""
    ordered = np.sort(intervals)
    for u in ordered:
        if np.sum(np.abs(ordered / u - 1.0) < 0.1) >= 0.2 * len(ordered):
            return float(u)
    return float(np.median(ordered))


def _beat(lag: np.ndarray, weight: np.ndarray, unit: float) -> tuple[float, int]:
    """The beat period the intervals support most, the prior weighed in, among
    1-4 tatums (a beat of 1.25 or 1.5 quarters, a syncopation's, is none);
    and how many tatums it is."""
    h = _histogram(lag, weight)

    def at(period: float) -> float:
        i = int(math.floor(math.log(period / _EDGES[0]) / _STEP))
        return float(h[i]) if 0 <= i < len(h) else 0.0

    best, best_score, best_k = unit, -1.0, 1
    for k in (1, 2, 3, 4):
        period = k * unit
        if not MIN_LAG_S <= period <= MAX_LAG_S:
            continue
        own = at(period)
        score = own + sum(share * min(own, at(multiple * period)) for multiple, share in COMB)
        score *= math.exp(-0.5 * (math.log2(period / PRIOR_BEAT_S) / PRIOR_OCTAVES) ** 2)
        if score > best_score:
            best, best_score, best_k = period, score, k
    # refine: the weighted mean of the intervals near 1, 2, 3, 4 beats, each divided down
    k = np.rint(lag / best)
    near = (k >= 1) & (k <= 4) & (np.abs(lag / np.maximum(k, 1) / best - 1.0) < REFINE)
    if near.any():
        best = float(np.sum(weight[near] * lag[near] / k[near]) / np.sum(weight[near]))
    return best, best_k


def _compound(intervals: np.ndarray, beat: float) -> bool:
    def near(x: float) -> int:
        return int(np.sum(np.abs(intervals / x - 1.0) < 0.12))
    third, two_thirds, half = near(beat / 3.0), near(2.0 * beat / 3.0), near(beat / 2.0)
    return third > 2 * two_thirds and third > half and third > 0.25 * len(intervals)


def _explained(intervals: np.ndarray, beat: float) -> float:
    """The share of adjacent intervals on the beat's grid (quarters of it to 4 beats)."""
    if not len(intervals):
        return 0.0
    ratio = intervals / beat
    grid = np.array([0.25, 1 / 3, 0.5, 2 / 3, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0])
    off = np.min(np.abs(ratio[:, None] / grid[None, :] - 1.0), axis=1)
    return float(np.mean(off < 0.06))


def estimate(state: TempoState, now: float) -> TempoEstimate | None:
    """The tempo the onsets heard by ``now`` say, or None while they are too few."""
    rhythm = _recent(state.rhythm, now)
    melody = _recent(state.melody, now)
    source, onsets = ("rhythm", rhythm) if len(rhythm) >= MIN_RHYTHM else ("melody", melody)
    if len(onsets) < MIN_ONSETS:
        return None
    lag, weight = _pairs(onsets, now)
    if not len(lag):
        return None
    both = np.sort(np.concatenate([melody, rhythm]))
    intervals = np.diff(both)
    intervals = intervals[intervals >= ONSET_GAP_S]
    if not len(intervals):
        return None
    beat, tatums = _beat(lag, weight, tatum(intervals))
    quarter = beat * 2.0 / 3.0 if tatums == 3 and _compound(intervals, beat) else beat
    confidence = _explained(np.diff(onsets), beat) * min(1.0, len(onsets) / (2 * MIN_ONSETS))
    return TempoEstimate(min(400.0, max(20.0, 60.0 / quarter)), round(confidence, 3), now, source)
