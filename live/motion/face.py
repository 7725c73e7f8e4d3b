"""The face and the breath (docs/DESIGN.md "The face layer"): blinks, gaze,
expressions from the music, and a continuous breath, as pure functions of a
:class:`FaceTrack` (what the planned phrases say about the music) and time.

The track grows by one :class:`Phrase` per planned segment
(``FaceTrack.appended``), everything about a phrase worked out then, from
its own notes and the phrases before it (what is known when it is planned).
``face_at(track, t)`` reads only phrases that started at or before ``t``,
and the seeded hash of ``t``'s neighbourhood, so a live frame (the track as
planned so far) and an offline render (the whole track) give the same face
by construction; a seed makes every render of a piece blink alike.

- **Blinks**: one candidate per ``BLINK_CELL_S`` cell at a hashed place in
  it (intervals 0.5-10 s, about 11 a minute), each kept with a probability
  that falls with the phrase's energy (``SKIP_AT_ENERGY``) and scales with
  ``motion.blinks``; one more just after each phrase of at least
  ``PHRASE_BLINK_MIN_S`` ends, which clears candidates just before and after
  it. No two candidates in a row are skipped for energy, so the longest
  stare is about 14 s. A blink closes in ``CLOSE_S``, holds shut ``SHUT_S`` (longer than a
  60 fps frame, so every frame rate sees it shut) and opens in ``OPEN_S``.
- **Gaze**: toward the camera, fixations of about ``FIX_S`` joined by
  ``SACCADE_S`` saccades of a few degrees; a glance toward the leading hand
  at each phrase start. Yaw and pitch of both eyes, radians (yaw + toward the
  avatar's left, pitch + up), ``motion.gaze`` scaling both.
- **Expressions**: Joy in loud, bright, major phrases, Fun in loud, lively
  ones, Sorrow in soft minor ones; low (``*_MAX``), eased over
  ``EXPR_EASE_S`` from phrase to phrase and back to neutral in silence,
  scaled by ``motion.expressions``.
- **Breath**: 12-20 breaths a minute by the phrase's energy (slower and
  deeper when calm), the idle's rate in silence; its phase runs on across
  phrases. Where the idle breathes (live/motion/idle.py: wrists and head in
  a stillness), the chest takes the idle's phase as the idle eases in, so
  the whole body breathes as one (``breath_with_idle``).
"""
from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from live.midi.notes import Note
from live.motion.idle import BREATH_S, Stillness, body_breath
from live.motion.params import MotionParams

# blinks
BLINK_CELL_S = 5.5        # one candidate blink per cell of this length ...
BLINK_SPREAD = (0.2, 0.8)     # ... at a hashed share of it within these
SKIP_AT_ENERGY = 0.4      # a candidate is skipped with this probability at energy 1 (intense: fewer)
PHRASE_BLINK_MIN_S = 2.0  # a phrase this long ends with a blink ...
PHRASE_BLINK_DELAY_S = 0.12   # ... this long after its last note stops
CLEAR_BEFORE_S = 0.8      # candidates this close before a phrase's end blink are dropped ...
CLEAR_AFTER_S = 1.2       # ... and this close after it
CLOSE_S, SHUT_S, OPEN_S = 0.045, 0.025, 0.075   # a blink: 145 ms, eased in and out
BLINK_S = CLOSE_S + SHUT_S + OPEN_S
# gaze
FIX_S = 1.4               # fixations last about this (jittered by +-FIX_JITTER of it)
FIX_JITTER = 0.3
SACCADE_S = 0.04          # a saccade's length
SACCADE_YAW = math.radians(3.0)     # fixations within +- these of the camera
SACCADE_PITCH = math.radians(2.0)
GLANCE_MIN_S = 1.0        # a phrase this long begins with a glance at the leading hand ...
GLANCE_IN_S, GLANCE_HOLD_S, GLANCE_OUT_S = 0.06, 0.5, 0.15   # ... a saccade there, a look, back
GLANCE_DEFAULT = (math.radians(-12.0), math.radians(-10.0))   # where it looks with no hand given
EYE_YAW_MAX = math.radians(25.0)    # the eyes turn at most this far (yaw) ...
EYE_PITCH = (math.radians(-20.0), math.radians(15.0))          # ... and within this (pitch)
EYE_REST_PER_HEAD = (0.15, 0.35, 0.4)   # the left eye from Head, per metre of head (to its top)
# expressions
JOY_MAX, FUN_MAX, SORROW_MAX = 0.4, 0.3, 0.35   # at motion.expressions 1
LOUD = (0.55, 0.85)       # the level (0 pp .. 1 ff) read as not loud .. loud
SOFT = (0.45, 0.2)        # ... as not soft .. soft
LIVELY = (2.0, 6.0)       # notes per second read as calm .. lively
MINOR = (-0.02, 0.12)     # the minor key's correlation over the major's read as major .. minor
BRIGHT_SEMITONES = 7.0    # a phrase this far above the running mean pitch is bright
PITCH_SHARE = 0.3         # the running mean pitch moves this share toward each phrase
MODE_WINDOW_S = 10.0      # the key is read from the phrases ending within this before one starts
EXPR_EASE_S = 1.2         # expressions ease between phrases over this ...
SILENT_HOLD_S = 1.0       # ... and, this long after a phrase ends with none after it, to neutral
# breath
BREATH_BPM = (12.0, 20.0)  # breaths a minute when calm .. energetic
BREATH_DEPTH = (1.0, 0.6)  # the breath's depth when calm .. energetic (1: the idle's)
SILENT_BPM = 60.0 / BREATH_S   # in silence: the idle's rate

EXPRESSIONS = ("joy", "fun", "sorrow")   # the eased values, then the breath's depth

# Krumhansl-Kessler key profiles (C major, C minor)
_MAJOR = np.array([6.35, 2.23, 3.48, 2.33, 4.38, 4.09, 2.52, 5.19, 2.39, 3.66, 2.29, 2.88])
_MINOR = np.array([6.33, 2.68, 3.52, 5.38, 2.60, 3.53, 2.54, 4.75, 3.98, 2.69, 3.34, 3.17])
_PROFILES = np.array([np.roll(p, k) for p in (_MAJOR, _MINOR) for k in range(12)])  # (24, 12)
_PROFILES = (_PROFILES - _PROFILES.mean(axis=1, keepdims=True))
_PROFILES /= np.linalg.norm(_PROFILES, axis=1, keepdims=True)

_M64 = (1 << 64) - 1


def unit_hash(seed: int, k: int, salt: int) -> float:
    """A number in [0, 1) from (seed, k, salt): splitmix64's finaliser, so
    neighbouring cells are unrelated and every run draws alike."""
    x = (seed * 0x9E3779B97F4A7C15 + k * 0xBF58476D1CE4E5B9 + salt * 0x94D049BB133111EB
         + 0x632BE59BD9B4E019) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return ((x ^ (x >> 31)) >> 11) / float(1 << 53)


def _ease(x: float) -> float:
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    return x * x * (3.0 - 2.0 * x)


def _ramp(x: float, lo: float, hi: float) -> float:
    return _ease((x - lo) / (hi - lo))


@dataclass(frozen=True, slots=True)
class Phrase:
    """What the face knows of one planned segment."""

    start_s: float
    end_s: float
    energy: float                   # 0 calm .. 1 intense
    blinks: float                   # motion.blinks: the share of candidates kept
    gaze: float                     # motion.gaze
    targets: tuple[float, ...]      # joy, fun, sorrow, breath depth the phrase eases toward
    silent: tuple[float, ...]       # ... and what its silence after eases toward
    at_start: tuple[float, ...]     # the eased values when it starts (where the last left them)
    rate_hz: float                  # breaths per second while it plays
    phase: float                    # the breath's phase (cycles) when it starts
    histogram: tuple[float, ...]    # its pitch classes, duration-weighted (the key's reading)
    pitch: float                    # its mean pitch, duration-weighted


@dataclass(frozen=True, slots=True)
class FaceTrack:
    phrases: tuple[Phrase, ...] = ()
    starts: tuple[float, ...] = ()
    seed: int = 0
    mean_pitch: float = math.nan    # the running mean pitch the next phrase is heard against
    origin: float = 0.0             # the show's start: the blinks' and fixations' cells count from it

    def appended(self, notes: Sequence[Note], start_s: float, end_s: float, level: float,
                 params: MotionParams) -> FaceTrack:
        """The track with one more phrase (its notes, span, loudness level and params)."""
        phrase, mean = _phrase(self, tuple(notes), start_s, end_s, level, params)
        return FaceTrack(self.phrases + (phrase,), self.starts + (phrase.start_s,), self.seed, mean,
                         self.origin)

    def since(self, t: float) -> FaceTrack:
        """The phrases still read at ``t`` or later (the face from ``t`` on unchanged:
        the two last begun, and those the key is read from)."""
        k = max(0, bisect_right(self.starts, t) - 2)
        while k > 0 and self.phrases[k - 1].end_s >= t - MODE_WINDOW_S:
            k -= 1
        return self if k == 0 else FaceTrack(self.phrases[k:], self.starts[k:], self.seed,
                                             self.mean_pitch, self.origin)


def _histogram(pitched: Sequence[Note]) -> tuple[np.ndarray, float]:
    h = np.zeros(12)
    total = weight = 0.0
    for n in pitched:
        w = max(n.duration_s, 0.05)
        h[int(n.pitch or 0) % 12] += w
        total += w * float(n.pitch or 0)
        weight += w
    return h, total / weight if weight else math.nan


def minor_share(histogram: np.ndarray) -> float:
    """0 (major) .. 1 (minor): the best minor key's correlation with the
    pitch classes over the best major key's (Krumhansl-Schmuckler)."""
    h = histogram - histogram.mean()
    norm = float(np.linalg.norm(h))
    if norm < 1e-9:
        return 0.0
    r = _PROFILES @ (h / norm)
    return _ramp(float(r[12:].max() - r[:12].max()), *MINOR)


def _phrase(track: FaceTrack, notes: tuple[Note, ...], start_s: float, end_s: float,
            level: float, params: MotionParams) -> tuple[Phrase, float]:
    pitched = [n for n in notes if not n.is_rest and n.pitch is not None]
    hist, pitch = _histogram(pitched)
    window = hist.copy()
    for p in reversed(track.phrases):
        if p.end_s < start_s - MODE_WINDOW_S:
            break
        window += np.asarray(p.histogram)
    minor = minor_share(window)
    span = max(end_s - start_s, 1e-3)
    lively = _ramp(len(pitched) / span, *LIVELY)
    energy = 0.6 * level + 0.4 * lively
    mean = track.mean_pitch
    if math.isnan(pitch):
        bright = 0.5
    else:
        bright = 0.5 if math.isnan(mean) else min(1.0, max(0.0, 0.5 + (pitch - mean) / BRIGHT_SEMITONES))
        mean = pitch if math.isnan(mean) else mean + PITCH_SHARE * (pitch - mean)
    loud, soft = _ramp(level, *LOUD), _ramp(level, *SOFT)
    e = params.expressions
    joy = e * JOY_MAX * loud * (0.4 + 0.6 * bright) * (1.0 - minor) * (1.0 - 0.5 * lively)
    fun = e * FUN_MAX * loud * lively * (1.0 - minor)
    sorrow = e * SORROW_MAX * soft * minor
    calm = 1.0 - energy
    depth = params.breath * (BREATH_DEPTH[1] + (BREATH_DEPTH[0] - BREATH_DEPTH[1]) * calm)
    rate = (BREATH_BPM[1] + (BREATH_BPM[0] - BREATH_BPM[1]) * calm) / 60.0
    if track.phrases:
        last = track.phrases[-1]
        at_start = _eased(last, start_s)
        phase = _phase(last, start_s)
    else:
        at_start = (0.0, 0.0, 0.0, params.breath)
        phase = 0.0
    phrase = Phrase(start_s, max(end_s, start_s), energy, params.blinks, params.gaze,
                    (joy, fun, sorrow, depth), (0.0, 0.0, 0.0, params.breath), at_start,
                    rate, phase, tuple(hist.tolist()), pitch)
    return phrase, mean


def _eased(p: Phrase, t: float) -> tuple[float, ...]:
    """The eased values (joy, fun, sorrow, breath depth) at ``t`` in ``p``'s rule."""
    x = _ease((t - p.start_s) / EXPR_EASE_S)
    on = tuple(a + (b - a) * x for a, b in zip(p.at_start, p.targets, strict=True))
    quiet = p.end_s + SILENT_HOLD_S
    if t <= quiet:
        return on
    held = _eased(p, quiet)
    y = _ease((t - quiet) / EXPR_EASE_S)
    return tuple(a + (b - a) * y for a, b in zip(held, p.silent, strict=True))


def _phase(p: Phrase, t: float) -> float:
    """The breath's phase (cycles) at ``t`` in ``p``'s rule."""
    playing = min(t, p.end_s) - p.start_s
    return p.phase + p.rate_hz * max(playing, 0.0) + SILENT_BPM / 60.0 * max(t - p.end_s, 0.0)


# --- blinks -------------------------------------------------------------------------


def blink_shape(u: float) -> float:
    """A blink's closure ``u`` seconds after it starts: 0 open .. 1 shut."""
    if u < 0.0 or u >= BLINK_S:
        return 0.0
    if u < CLOSE_S:
        return _ease(u / CLOSE_S)
    if u < CLOSE_S + SHUT_S:
        return 1.0
    return 1.0 - _ease((u - CLOSE_S - SHUT_S) / OPEN_S)


def _ruling(track: FaceTrack, t: float) -> int:
    return bisect_right(track.starts, t) - 1


def _phrase_blink(p: Phrase) -> float | None:
    """When the blink at ``p``'s end starts (None: too short a phrase, or blinks off)."""
    if p.end_s - p.start_s < PHRASE_BLINK_MIN_S or p.blinks <= 0.0:
        return None
    return p.end_s + PHRASE_BLINK_DELAY_S


def _candidate_kept(track: FaceTrack, k: int, b: float) -> bool:
    i = _ruling(track, b)
    if i < 0:
        energy, share = 0.0, 1.0
    else:
        p = track.phrases[i]
        energy = p.energy if b <= p.end_s + SILENT_HOLD_S else 0.0
        share = p.blinks
        if unit_hash(track.seed, k, 2) >= share:
            return False
        for q in track.phrases[max(0, i - 1):i + 1]:
            end = _phrase_blink(q)
            if end is not None and -CLEAR_BEFORE_S <= b - end <= CLEAR_AFTER_S:
                return False
    skip = SKIP_AT_ENERGY * energy     # never two in a row: no stare of three cells
    return unit_hash(track.seed, k, 1) >= skip or unit_hash(track.seed, k - 1, 1) < skip


def blink_starts(track: FaceTrack, t0: float, t1: float) -> list[float]:
    """When the blinks starting in [t0, t1) start, in order."""
    out = []
    lo, hi = BLINK_SPREAD
    o = track.origin
    for k in range(math.floor((t0 - o) / BLINK_CELL_S) - 1, math.floor((t1 - o) / BLINK_CELL_S) + 1):
        b = o + (k + lo + (hi - lo) * unit_hash(track.seed, k, 0)) * BLINK_CELL_S
        if t0 <= b < t1 and _candidate_kept(track, k, b):
            out.append(b)
    for p in track.phrases:
        end = _phrase_blink(p)
        if end is not None and t0 <= end < t1:
            out.append(end)
    return sorted(out)


def blink_at(track: FaceTrack, t: float) -> float:
    """The eyelids' closure at ``t``, 0 open .. 1 shut."""
    w = 0.0
    lo, hi = BLINK_SPREAD
    o = track.origin
    k0 = math.floor((t - o - BLINK_S) / BLINK_CELL_S)
    for k in range(k0, math.floor((t - o) / BLINK_CELL_S) + 1):
        b = o + (k + lo + (hi - lo) * unit_hash(track.seed, k, 0)) * BLINK_CELL_S
        if b <= t < b + BLINK_S and _candidate_kept(track, k, b):
            w = max(w, blink_shape(t - b))
    i = _ruling(track, t)
    for p in track.phrases[max(0, i - 1):i + 1]:
        end = _phrase_blink(p)
        if end is not None:
            w = max(w, blink_shape(t - end))
    return w


# --- gaze ---------------------------------------------------------------------------


def _fixation_start(seed: int, k: int) -> float:
    return (k + FIX_JITTER * (2.0 * unit_hash(seed, k, 3) - 1.0)) * FIX_S


def _fixation(seed: int, k: int) -> tuple[float, float]:
    return (SACCADE_YAW * (2.0 * unit_hash(seed, k, 4) - 1.0),
            SACCADE_PITCH * (2.0 * unit_hash(seed, k, 5) - 1.0))


def look_toward(eye: Sequence[float], target: Sequence[float]) -> tuple[float, float]:
    """(yaw, pitch) from the point ``eye`` toward ``target`` (character frame:
    +x the avatar's left, +y up, +z its front), within the eyes' reach."""
    dx, dy, dz = (float(target[i]) - float(eye[i]) for i in range(3))
    yaw = math.atan2(dx, max(dz, 1e-3))
    pitch = math.atan2(dy, math.hypot(dx, max(dz, 1e-3)))
    return (min(EYE_YAW_MAX, max(-EYE_YAW_MAX, yaw)), min(EYE_PITCH[1], max(EYE_PITCH[0], pitch)))


def gaze_at(track: FaceTrack, t: float,
            glance: tuple[float, float] = GLANCE_DEFAULT) -> tuple[float, float]:
    """(yaw, pitch) of the eyes at ``t``; ``glance``: where the leading hand is."""
    i = _ruling(track, t)
    scale = track.phrases[i].gaze if i >= 0 else (track.phrases[0].gaze if track.phrases else 1.0)
    if scale <= 0.0:
        return 0.0, 0.0
    seed, u = track.seed, t - track.origin
    k = math.floor(u / FIX_S) + 1
    while _fixation_start(seed, k) > u:
        k -= 1
    yaw, pitch = _fixation(seed, k)
    x = (u - _fixation_start(seed, k)) / SACCADE_S
    if x < 1.0:
        y0, p0 = _fixation(seed, k - 1)
        s = _ease(x)
        yaw, pitch = y0 + (yaw - y0) * s, p0 + (pitch - p0) * s
    if i >= 0:
        p = track.phrases[i]
        u = t - p.start_s
        if p.end_s - p.start_s >= GLANCE_MIN_S and u < GLANCE_IN_S + GLANCE_HOLD_S + GLANCE_OUT_S:
            w = _ease(u / GLANCE_IN_S) * (1.0 - _ease((u - GLANCE_IN_S - GLANCE_HOLD_S) / GLANCE_OUT_S))
            yaw += w * (glance[0] - yaw)
            pitch += w * (glance[1] - pitch)
    return scale * yaw, scale * pitch


# --- expressions and breath ----------------------------------------------------------


def expressions_at(track: FaceTrack, t: float) -> tuple[float, ...]:
    """(joy, fun, sorrow, breath depth) at ``t``: neutral before the first phrase."""
    i = _ruling(track, t)
    if i < 0:
        return (0.0, 0.0, 0.0, track.phrases[0].at_start[3] if track.phrases else 1.0)
    return _eased(track.phrases[i], t)


def breath_at(track: FaceTrack, t: float) -> float:
    """The chest's breath at ``t``: 0 (out) .. its depth (in; 1 is the idle's)."""
    i = _ruling(track, t)
    if i < 0:
        phase = (t - (track.starts[0] if track.starts else track.origin)) * SILENT_BPM / 60.0
        depth = track.phrases[0].at_start[3] if track.phrases else 1.0
    else:
        p = track.phrases[i]
        phase, depth = _phase(p, t), _eased(p, t)[3]
    return depth * 0.5 * (1.0 - math.cos(2.0 * math.pi * phase))


def breath_with_idle(track: FaceTrack, still: Stillness | None, t: float, idle: float) -> float:
    """``breath_at``, taking the idle's phase where the body idles (``still``,
    the plan's stillness; ``idle``, motion.idle), so chest and wrists breathe as one."""
    b = breath_at(track, t)
    if still is None or idle <= 0.0:
        return b
    got = body_breath(still, t)
    if got is None:
        return b
    w, u = got
    depth = expressions_at(track, t)[3]
    return (1.0 - w) * b + w * depth * 0.5 * (1.0 - math.cos(2.0 * math.pi * u / BREATH_S))


# --- the whole face --------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Face:
    """One frame's face: eyelids, expressions (0..1), eyes (radians) and breath."""

    blink: float = 0.0
    joy: float = 0.0
    fun: float = 0.0
    sorrow: float = 0.0
    yaw: float = 0.0        # both eyes, + toward the avatar's left
    pitch: float = 0.0      # + up
    breath: float = 0.0     # the chest's breath, 0 out .. ~1 in


NEUTRAL = Face()


def faded(face: Face, weight: float) -> Face:
    """``face`` eased toward NEUTRAL by ``weight`` (0: as it is, 1: neutral):
    a stopping show's face goes to rest with its body (live/runtime/stop_ease.py)."""
    keep = 1.0 - min(1.0, max(0.0, weight))
    return Face(*(keep * getattr(face, name) for name in Face.__slots__))


def glancing(track: FaceTrack, t: float) -> bool:
    """Whether the eyes glance at the leading hand at ``t`` (only then is the hand asked)."""
    i = _ruling(track, t)
    if i < 0:
        return False
    p = track.phrases[i]
    return (p.end_s - p.start_s >= GLANCE_MIN_S and p.gaze > 0.0
            and t - p.start_s < GLANCE_IN_S + GLANCE_HOLD_S + GLANCE_OUT_S)


def eye_point(rig: Any) -> tuple[float, float, float]:
    """Between the eyes at rest, in the character frame (the rig's root chain
    to skullbase, then the eyes' place in the head's proportions)."""
    j = rig.index("skullbase")
    x = y = z = 0.0
    while j >= 0:
        ox, oy, oz = (float(v) for v in rig.offsets[j])
        x, y, z = x + ox, y + oy, z + oz
        j = rig.parents[j]
    tip = rig.end_sites[rig.index("skullbase")] or (0.0, 0.2, 0.0)
    size = math.dist(tip, (0.0, 0.0, 0.0))
    return x, y + EYE_REST_PER_HEAD[1] * size, z + EYE_REST_PER_HEAD[2] * size


Hand = Callable[[float], Sequence[float]]


def face_at(track: FaceTrack, t: float, hand: Hand | None = None,
            eye: Sequence[float] = (0.0, 1.6, 0.1), still: Stillness | None = None,
            idle: float = 1.0) -> Face:
    """The face at ``t`` (the live path: plain floats, a few bisects).
    ``hand(t)``: the leading hand's target (character frame), asked only
    while the eyes glance at it; ``eye``: where they look from (``eye_point``);
    ``still``, ``idle``: the plan's stillness and motion.idle (the breath)."""
    joy, fun, sorrow, _ = expressions_at(track, t)
    glance = GLANCE_DEFAULT
    if hand is not None and glancing(track, t):
        glance = look_toward(eye, hand(t))
    yaw, pitch = gaze_at(track, t, glance)
    return Face(blink_at(track, t), joy, fun, sorrow, yaw, pitch,
                breath_with_idle(track, still, t, idle))


FIELDS = ("blink", "joy", "fun", "sorrow", "yaw", "pitch", "breath")


def face_many(track: FaceTrack, times: np.ndarray, hand: Hand | None = None,
              eye: Sequence[float] = (0.0, 1.6, 0.1), still: Stillness | None = None,
              idle: float = 1.0) -> np.ndarray:
    """``face_at`` at many times, (n, 7) in ``FIELDS`` order (offline: the same
    arithmetic, time by time)."""
    times = np.asarray(times, dtype=float).reshape(-1)
    out = np.empty((len(times), 7))
    for j, t in enumerate(times.tolist()):
        f = face_at(track, t, hand, eye, still, idle)
        out[j] = (f.blink, f.joy, f.fun, f.sorrow, f.yaw, f.pitch, f.breath)
    return out


def track_of(segments: Sequence[Any], plans: Sequence[Any], seed: int = 0) -> FaceTrack:
    """The face track of planned segments (``plan_song``'s ``plans`` with the
    segments they were planned from)."""
    track = FaceTrack(seed=seed)
    for segment, plan in zip(segments, plans, strict=True):
        track = track.appended(segment.notes, plan.start_s,
                               plan.end_s, plan.level,
                               plan.params)
    return track
