"""A left hand that takes part (docs/MOTION.md "Left hand").

By the segment's loudness level (live/motion/expression.py):

- loud (``left_join_level`` and above) and louder than the piece's recent
  mean (a climax, not every bar of a loud piece): the left hand joins the right,
  mirroring its beats across the body (each beat keyframe mirrored, the hand
  falling into it with the right's sudden stop), kept on its own side of the
  midline so the hands never meet;
- between: the long-note extensions and staccato drops of
  live/motion/gestures.py, and a mark of the phrase's end: a lift and a fall
  onto the segment's last beat;
- soft (under ``left_mark_level``): only long notes and staccato; pianissimo
  (under ``left_rest_level``) it rests.

Every gesture starts and ends at home within the segment, so the left hand
still needs no state between segments.
"""
from __future__ import annotations

import numpy as np

from live.midi.notes import Note
from live.motion.expression import Expression
from live.motion.gestures import left_hand
from live.motion.keyframes import Keyframes, Kind
from live.motion.params import MotionParams
from live.motion.reach import BodyFrame, inside_sphere
from live.motion.speed_profiles import End, Start, profile
from live.motion.timeline import Pieces, make_pieces

CLIMAX = 0.03           # ... and only where the level rises this far over its running mean
LEFT_CLEAR = 0.5        # the mirrored hand stays this far (arm lengths) on its side of the midline:
                        # the hands, pointing inward, stay clear of each other
JOIN_MIN_GAP_S = 0.3    # mirrored beats closer than this are one gesture
HANDS_CLEAR = 0.36      # a join or mark keeps the wrists this far apart (m) ...
CLEAR_FPS = 30.0        # ... checked at this rate
MARK_RISE_S = 0.4       # the phrase-end mark lifts and falls back home onto the beat over this long
MARK_FORWARD = 0.3      # share of the lift that goes forward as well as up


def _straight(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([a, a + (b - a) / 3.0, b - (b - a) / 3.0, b])


def mirrored(points: np.ndarray, frame: BodyFrame) -> np.ndarray:
    """Right-hand points mirrored across the body's midline, kept on the left's
    side of it (LEFT_CLEAR) and within the left's reach."""
    mid = frame.torso_xz[0]
    side = np.sign(frame.shoulder_left[0] - mid) or 1.0
    out = np.array(points, dtype=float)
    out[..., 0] = 2.0 * mid - out[..., 0]
    out[..., 0] = mid + side * np.maximum(side * (out[..., 0] - mid), LEFT_CLEAR * frame.arm_left)
    return np.array([inside_sphere(p, frame.shoulder_left, frame.radius_left) for p in out])


Move = tuple[float, float, np.ndarray, np.ndarray, tuple[float, ...]]  # t0, t1, from, to, profile


def _pieces(moves: list[Move], home: np.ndarray) -> Pieces:
    if not moves:
        return make_pieces([], [], np.zeros((0, 4, 3)), np.zeros((0, 4)), home)
    moves.sort(key=lambda m: m[0])
    return make_pieces([m[0] for m in moves], [m[1] for m in moves],
                       np.stack([_straight(m[2], m[3]) for m in moves]),
                       np.array([m[4] for m in moves]), home)


def joined(kf: Keyframes, start_s: float, end_s: float, frame: BodyFrame,
           params: MotionParams) -> Pieces | None:
    """The left hand mirroring the right's beats, from home and back by ``end_s``."""
    ease = params.left_ease_s
    beats = [(float(t), p) for t, p, k in zip(kf.times, kf.points, kf.kinds, strict=True)
             if k == Kind.BEAT and start_s + ease <= t <= end_s - ease]
    kept: list[tuple[float, np.ndarray]] = []
    for t, p in beats:
        if not kept or t - kept[-1][0] >= JOIN_MIN_GAP_S:
            kept.append((t, p))
    if not kept:
        return None
    home = frame.home_left
    pts = mirrored(np.array([p for _, p in kept]), frame)
    snap = profile(Start.FROM_REST, End.STOP, params.stop_fraction, params.accel)
    calm = profile(Start.FROM_REST, End.SETTLE)
    moves: list[Move] = [(kept[0][0] - ease, kept[0][0], home, pts[0], snap)]
    for (t0, _), (t1, _), a, b in zip(kept, kept[1:], pts, pts[1:], strict=False):
        moves.append((t0, t1, a, b, snap))
    moves.append((kept[-1][0], kept[-1][0] + ease, pts[-1], home, calm))
    return _pieces(moves, home)


def phrase_mark(kf: Keyframes, start_s: float, frame: BodyFrame,
                params: MotionParams, busy: Pieces) -> Pieces | None:
    """A lift and a fall onto the segment's last beat, back home after, if the
    long-note and staccato gestures (``busy``) leave room."""
    beats = kf.times[kf.kinds == Kind.BEAT]
    if not len(beats):
        return None
    tb = float(beats[-1])
    a, b = max(start_s, tb - MARK_RISE_S), tb
    if tb - a < 0.1:
        return None
    if len(busy) and np.any((busy.t0 < b) & (busy.t0 + busy.dur > a)):
        return None
    home = frame.home_left
    lift = params.left_mark * frame.arm_left
    top = inside_sphere(home + np.array([0.0, lift, MARK_FORWARD * lift]),
                        frame.shoulder_left, frame.radius_left)
    snap = profile(Start.FROM_REST, End.STOP, params.stop_fraction, params.accel)
    calm = profile(Start.FROM_REST, End.SETTLE)
    # up and forward, then down onto the beat (a sudden stop at home)
    return _pieces([(a, 0.5 * (a + tb), home, top, calm),
                    (0.5 * (a + tb), tb, top, home, snap)], home)


def clear_of(left: Pieces, right: Pieces, clearance: float | None = None) -> bool:
    """Whether the left wrist keeps HANDS_CLEAR from the right one while its
    pieces run (sampled at CLEAR_FPS): the hands, pointing inward, must not meet."""
    if not len(left):
        return True
    t = np.arange(float(left.t0[0]), float((left.t0 + left.dur).max()), 1.0 / CLEAR_FPS)
    if not len(t):
        return True
    gap = np.linalg.norm(left.sample(t) - right.sample(t), axis=-1)
    return bool(gap.min() >= (HANDS_CLEAR if clearance is None else clearance))


def left_part(notes: tuple[Note, ...], kf: Keyframes, start_s: float, end_s: float,
              expr: Expression, frame: BodyFrame, params: MotionParams,
              right: Pieces) -> Pieces:
    """The left wrist's pieces for one segment of loudness ``expr``; a join or
    a mark that would bring the hands together (``right``) is left out."""
    level = expr.level
    if level >= params.left_join_level and expr.climax >= CLIMAX:
        join = joined(kf, start_s, end_s, frame, params)
        if join is not None and clear_of(join, right):
            return join
    if level < params.left_rest_level:
        return _pieces([], frame.home_left)
    base = left_hand(notes, frame, params)
    if level < params.left_mark_level:
        return base
    mark = phrase_mark(kf, start_s, frame, params, base)
    if mark is None or not clear_of(mark, right):
        return base
    return _merged(base, mark, frame.home_left)


def _merged(a: Pieces, b: Pieces, home: np.ndarray) -> Pieces:
    order = np.argsort(np.concatenate([a.t0, b.t0]), kind="stable")
    start = np.concatenate([a.t0, b.t0])[order]
    dur = np.concatenate([a.dur, b.dur])[order]
    return make_pieces(start, start + dur, np.concatenate([a.ctrl, b.ctrl])[order],
                       np.concatenate([a.prof, b.prof])[order], home)
