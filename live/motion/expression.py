"""Dynamics and phrase shape the gesture (docs/MOTION.md "Expression").

A segment's *level* (0 pianissimo .. 1 fortissimo) is its notes' loudness,
duration-weighted, lifted by accents and by a crescendo toward its end, then
smoothed against the level the segment before left (so neighbouring segments
differ only as much as the music does). The level scales the motion params the
segment is planned with, as tables of (at pp, at ff) values: soft passages are
small, low and close to the body, loud ones broad, high and further out, with
larger V's at beats and larger nods and sways. A long phrase sweeps a little
wider, a fast tempo a little narrower.

Everything downstream (the reach fit, the contact check, the speed fit that
plays a segment smaller) works on the scaled params, so the limits hold
whatever the dynamics ask.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from live.config.schema import Float
from live.midi.notes import Note
from live.motion.params import MotionParams

VEL_PP, VEL_FF = 30.0, 112.0    # MIDI velocities read as pp and ff (the level's 0 and 1)
ACCENT_GAIN = 0.25              # a segment's accents (loudest over mean, 0-1) add this share
TREND_GAIN = 0.3                # its crescendo (end over start, 0-1) adds this share
PHRASE_EXP = 0.5                # a phrase longer than the recent ones sweeps wider by
                                # (length / their mean) ** this ...
RANGE_EXP = 0.55               # ... one ranging wider than they do by (range / theirs) ** this
PHRASE_SHARE = 0.25             # the running means move this share toward each phrase
BEAT_REF_S = 0.5                # a beat this long (120 bpm) ...
TEMPO_EXP = 0.2                 # ... faster ones narrower by (beat / ref) ** this
SPAN_LIMITS = (0.65, 1.15)      # bounds of the phrase, range and tempo factor together (wider
                                # above let long phrases reach across the chest so fast that a
                                # small rig's upper arm turned over 8 deg per 60 fps frame)
SWEEP_KNEE = 0.6                # a sweep asked for above this share of the reachable width ...
SWEEP_MAX = 0.85                # ... is eased toward this share, never reaching it (at 1 its
                                # ends at mid height touch the reach sphere): louder is always
                                # a little wider, and shapes near the top still differ (0.95
                                # turned the upper arm too fast where the inner end nears the chest)
MEAN_SHARE = 0.2                # the running mean moves this share toward each segment's level
NO_LEVEL = -1.0                 # no segment before: the first one is not smoothed

# Per motion field: multiplier at pp and at ff (interpolated in the level,
# scaled toward 1 by ``dynamics``).
SCALED = {
    "sweep": (0.35, 1.25),
    "y_scale": (0.35, 1.05),
    "l1": (0.3, 1.35),
    "l2": (0.25, 1.35),
    "nod_deg": (0.35, 1.4),
    "sway_deg": (0.35, 1.3),
}
# Per motion field: offset (arm lengths) at pp and at ff.
SHIFTED = {
    "plane_depth": (-0.1, 0.04),
    "mid_height": (-0.07, 0.06),
}


# Variation per segment (``variation`` 1): relative spread of these fields ...
VARIED = {"sweep": 0.12, "y_scale": 0.12, "l1": 0.3, "l2": 0.3, "bounce": 0.25}
# ... and absolute spread (arm lengths) of these.
VARIED_SHIFT = {"inward": 0.04, "mid_height": 0.03}


@dataclass(frozen=True, slots=True)
class Phrases:
    """Running (geometric) means of the phrases' lengths and pitch ranges so
    far: a phrase is long or wide-ranging against the piece's own, so a slow
    air's phrases differ as much as a reel's (``count`` 0: none yet)."""

    log_length: float = 0.0
    log_range: float = 0.0
    count: int = 0


@dataclass(frozen=True, slots=True)
class Expression:
    level: float      # 0 pp .. 1 ff, smoothed
    span: float       # the phrase and tempo factor on the sweep's width
    mean: float       # a slow running mean of the level (what "louder than usual" is measured by)
    phrases: Phrases = Phrases()   # the running means with this phrase in

    @property
    def climax(self) -> float:
        """How far the level stands above the piece's recent mean."""
        return self.level - self.mean


def _bounds() -> dict[str, tuple[float, float]]:
    out = {}
    for f in fields(MotionParams):
        check = f.metadata.get("check")
        if isinstance(check, Float):
            out[f.name] = (check.lo, check.hi)
    return out


BOUNDS = _bounds()


def raw_level(notes: tuple[Note, ...]) -> float | None:
    """The segment's own loudness in [0, 1], None if it has no pitched note."""
    pitched = [n for n in notes if not n.is_rest]
    if not pitched:
        return None
    vel = np.array([n.intensity for n in pitched], dtype=float)
    weight = np.array([max(n.duration, 0.25) for n in pitched])
    mean = float(np.average(vel, weights=weight))
    accent = float(vel.max() - mean) / (VEL_FF - VEL_PP)
    half = max(1, len(vel) // 2)
    trend = float(vel[-half:].mean() - vel[:half].mean()) / (VEL_FF - VEL_PP)
    base = (mean - VEL_PP) / (VEL_FF - VEL_PP)
    return float(np.clip(base + ACCENT_GAIN * accent + TREND_GAIN * max(0.0, trend), 0.0, 1.0))


def phrase_measures(notes: tuple[Note, ...], start_s: float, end_s: float) -> tuple[float, float]:
    """(log length, log pitch range) of a phrase (a range of at least a tone)."""
    pitches = [n.pitch for n in notes if n.pitch is not None]
    ambitus = float(max(pitches) - min(pitches)) if pitches else 0.0
    return math.log(max(end_s - start_s, 1e-3)), math.log(max(2.0, ambitus))


def span_factor(notes: tuple[Note, ...], start_s: float, end_s: float,
                phrases: Phrases = Phrases()) -> tuple[float, Phrases]:
    """A phrase longer or ranging wider than the recent ones (``phrases``)
    sweeps wider, a fast tempo narrower (bounded); and the means with it in."""
    length, ambitus = phrase_measures(notes, start_s, end_s)
    if phrases.count:
        rel = PHRASE_EXP * (length - phrases.log_length) + RANGE_EXP * (ambitus - phrases.log_range)
        share = PHRASE_SHARE
    else:
        rel, share = 0.0, 1.0
    beat = 4.0 * float(np.median([n.sixteenth_s for n in notes])) if notes else BEAT_REF_S
    f = math.exp(rel) * (beat / BEAT_REF_S) ** TEMPO_EXP
    after = Phrases(phrases.log_length + share * (length - phrases.log_length),
                    phrases.log_range + share * (ambitus - phrases.log_range), phrases.count + 1)
    return float(np.clip(f, *SPAN_LIMITS)), after


def eased_sweep(asked: float, given: float) -> float:
    """The sweep share for ``asked``: as asked up to the knee (or ``given``,
    the unshaped value, if that is higher), then eased toward SWEEP_MAX
    (tanh: its slope 1 at the knee, so no corner), so a louder or longer
    phrase is always a little wider and the cap never flattens the shapes."""
    knee = max(SWEEP_KNEE, min(given, SWEEP_MAX - 0.05))
    if asked <= knee:
        return asked
    room = SWEEP_MAX - knee
    return knee + room * math.tanh((asked - knee) / room)


def expression(notes: tuple[Note, ...], start_s: float, end_s: float, before: float,
               before_mean: float, params: MotionParams,
               phrases: Phrases = Phrases()) -> Expression:
    """The segment's level, smoothed against ``before`` (the level the last
    segment left, NO_LEVEL for none), its span factor against the phrases
    before (``phrases``) and the running mean (``before_mean`` the last one)."""
    raw = raw_level(notes)
    if before < 0.0:
        level = raw if raw is not None else 0.5
    elif raw is None:
        level = before              # a segment of rests keeps the level
    else:
        level = before + params.dynamics_follow * (raw - before)
    mean = level if before_mean < 0.0 else before_mean + MEAN_SHARE * (level - before_mean)
    span, after = span_factor(notes, start_s, end_s, phrases)
    return Expression(level, span, mean, after)


def _lerp(pair: tuple[float, float], level: float) -> float:
    return pair[0] + (pair[1] - pair[0]) * level


def shaped(params: MotionParams, expr: Expression) -> MotionParams:
    """``params`` with the level's sizes applied (``dynamics`` 0: unchanged),
    each within its field's bounds."""
    amount = params.dynamics
    if amount == 0.0:
        return params
    neutral = params.dynamics_neutral
    changes = {}
    for name, pair in SCALED.items():
        gain = _lerp(pair, expr.level) / _lerp(pair, neutral)
        if name == "sweep":
            gain *= expr.span
        changes[name] = getattr(params, name) * (1.0 + amount * (gain - 1.0))
    for name, pair in SHIFTED.items():
        changes[name] = getattr(params, name) + amount * (_lerp(pair, expr.level)
                                                          - _lerp(pair, neutral))
    changes["sweep"] = eased_sweep(changes["sweep"], params.sweep)
    for name, value in changes.items():
        lo, hi = BOUNDS[name]
        changes[name] = float(min(hi, max(lo, value)))
    return replace(params, **changes)


def varied(params: MotionParams, index: int) -> MotionParams:
    """``params`` varied a little for the segment at ``index`` (its count in
    the piece: the same live and offline), seeded by ``variation_seed``, so a
    repeated passage is the same gesture, not a copy (``variation`` 0: exact)."""
    amount = params.variation
    if amount == 0.0:
        return params
    names = tuple(VARIED) + tuple(VARIED_SHIFT)
    u = np.random.default_rng((params.variation_seed, index)).uniform(-1.0, 1.0, len(names))
    changes = {}
    for k, name in enumerate(names):
        value = getattr(params, name)
        if name in VARIED:
            changes[name] = value * (1.0 + amount * VARIED[name] * u[k])
        else:
            changes[name] = value + amount * VARIED_SHIFT[name] * u[k]
    changes["sweep"] = min(changes["sweep"], max(params.sweep, SWEEP_MAX))
    for name, value in changes.items():
        lo, hi = BOUNDS[name]
        changes[name] = float(min(hi, max(lo, value)))
    return replace(params, **changes)
