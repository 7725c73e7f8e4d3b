"""The motion plan: the segment plans in order and the timelines they make,
sampled at any time as body targets for the IK (docs/DESIGN.md §4), and the
state one segment's plan hands the next (``MotionState``), resumed when the
next segment comes late (``MotionPlan.resume_state``).

The live daemon appends each committed segment's plan
(live/motion/planner.py ``plan_segment``) and samples frame by frame with
``MotionPlan.sample``; an offline render samples every frame at once with
``sample_many``. Both run the same arithmetic.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from live.body.ik import BodyTargets
from live.body.rig import Rig
from live.motion import sampling
from live.motion.gestures import RhythmState
from live.motion.idle import CONSTS as IDLE_CONSTS
from live.motion.idle import TORSO_GAP_S, Stillness, idle_many, still_gaps
from live.motion.keyframes import KIND_NAMES, Keyframes, Kind
from live.motion.params import MotionParams
from live.motion.reach import body_frame
from live.motion.speed_profiles import Start
from live.motion.style import Style, StyleState
from live.motion.timeline import Extremes, Pieces, Timeline, make_pieces
from live.motion.trajectory import Leave

JOIN_TOL = 1e-4       # a left-hand gesture further than this from the hand is moved to it (m)


@dataclass(frozen=True, slots=True)
class MotionState:
    """What one segment's plan hands the next. ``hand`` None: at the ready pose."""

    time_s: float = -math.inf       # when the hand is at ``hand`` (the last keyframe)
    hand: np.ndarray | None = None
    leave: Leave = field(default_factory=Leave.straight)
    start: Start = Start.FROM_REST  # how the next piece sets off from ``hand``
    at_beat: bool = False           # ``hand`` is at a beat: the hand holds there a moment
    free_s: float = -math.inf       # the previous segment's end
    ready: np.ndarray | None = None  # where the previous tail put the hand at rest
    direction: int = 1              # sweep direction of the next segment (+1: toward +x)
    rhythm: RhythmState = field(default_factory=RhythmState)
    segments: int = 0               # segments planned so far
    style: StyleState = field(default_factory=StyleState)  # what the auto style has heard
    weight_side: float = 1.0        # the leg the weight is on: +1 the left, -1 the right
    shift_s: float = -math.inf      # when it last moved there (-inf: no segment yet)


@dataclass(frozen=True, slots=True)
class SegmentPlan:
    index: int                      # position of the segment in the plan
    note_start: int                 # the segment's first note index in the piece
    start_s: float
    end_s: float
    direction: int
    keyframes: Keyframes
    y_factor: float                 # Figure 8's rescale (keyframes x trajectory), 1 = none
    shrunk: bool                    # controls pulled toward chords (reach lost in x)
    moved_targets: int              # keyframes the contact check moved off the torso
    chain: np.ndarray               # (pieces, 4, 3) lead-in, one per note, to the sweep's end
    right: Pieces
    left: Pieces
    nod: Extremes
    sway: Extremes
    params: MotionParams            # as given (the level's and variation's sizes laid over them)
    level: float = 0.5              # the segment's loudness level, 0 pp .. 1 ff (expression.py)
    style: Style | None = None      # what the auto style chose (style.py), None for a fixed preset
    weight_side: float = 1.0        # the leg the weight is on: +1 the left, -1 the right (stance.py)
    shift_s: float = -math.inf      # when the weight last moved (a segment's start; stance.py)

    def keyframe_records(self) -> list[dict[str, Any]]:
        kf = self.keyframes
        return [{"t": round(float(t), 6), "x": round(float(p[0]), 6), "y": round(float(p[1]), 6),
                 "z": round(float(p[2]), 6), "note_index": self.note_start + k,
                 "kind": KIND_NAMES[Kind(int(kind))]}
                for k, (t, p, kind) in enumerate(zip(kf.times, kf.points, kf.kinds, strict=True))]


# a plan with no lift: an Extremes line the kernel does not read
_NO_LIFT = Timeline((Extremes(np.zeros(1), np.zeros(1)),)).line


@dataclass(frozen=True, slots=True)
class MotionPlan:
    """Segment plans in order and the four timelines they make."""

    rig: Rig
    pivot: np.ndarray                # vl5 at rest: the torso sways about it
    plans: tuple[SegmentPlan, ...]
    right: Timeline
    left: Timeline
    nod: Timeline
    sway: Timeline
    follow: tuple[float, float] = (0.0, 0.1)   # wrist_follow, wrist_lag_s of the latest params
    lift: Timeline | None = None     # live follow: the beat's rebound, added to the right hand's height
    # the quiet idle (live/motion/idle.py): when the body may first idle (the
    # show's start; +inf: not yet), and (its scale, the arm length in m)
    idle_from: float = 0.0
    idle: tuple[float, float] = (0.0, 0.0)
    # Derived when the plan is made (on the worker that plans): a frame only
    # samples, with what ``kernel_args`` and ``limb_table`` hand it.
    _pivot_xy: tuple[float, float] = field(init=False, repr=False, compare=False)
    _gaps: Stillness = field(init=False, repr=False, compare=False)
    _args: tuple[Any, ...] = field(init=False, repr=False, compare=False)
    _limbs: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_pivot_xy", (float(self.pivot[0]), float(self.pivot[1])))
        torso = [(line.starts, line.parts) for line in (self.nod, self.sway)]
        hands = [(line.starts, line.parts) for line in (self.right, self.left, self.lift)
                 if line is not None]
        object.__setattr__(self, "_gaps", Stillness(still_gaps(hands + torso, self.idle_from),
                                                    still_gaps(torso, self.idle_from, TORSO_GAP_S)))
        lift = self.lift.line if self.lift is not None else _NO_LIFT
        gain, lag = self.follow
        object.__setattr__(self, "_args", (
            *self.right.line, *self.left.line, *self.nod.line, *self.sway.line,
            self.lift is not None, *lift, *self._gaps.arrays, IDLE_CONSTS,
            float(self.idle[0]), float(self.idle[1]), *self._pivot_xy,
            float(gain), float(lag)))
        rows = [_limb_row(p.start_s, p.end_s, p.params, p.level, p.weight_side)
                for p in self.plans] or [_limb_row(math.inf, math.inf, MotionParams(), 0.5, 1.0)]
        arr = np.array(rows, dtype=float).reshape(len(rows), len(LIMB_COLUMNS))
        object.__setattr__(self, "_limbs", (np.ascontiguousarray(arr[:, 0]), arr))

    def still(self) -> Stillness:
        """Where the body, and where head and torso, have nothing to do."""
        return self._gaps

    def idling_from(self, t: float) -> MotionPlan:
        """This plan, the body free to idle from ``t`` on (a live show's start)."""
        return replace(self, idle_from=t)

    @classmethod
    def empty(cls, rig: Rig, params: MotionParams, idle_from: float = 0.0) -> MotionPlan:
        """A plan with no segments yet: the body holds its ready pose (and
        idles, from ``idle_from`` on)."""
        frame = body_frame(rig, params)

        def still(p: np.ndarray) -> Timeline:
            return Timeline((make_pieces([], [], np.zeros((0, 4, 3)), np.zeros((0, 4)), p),))
        zero = Timeline((Extremes(np.array([-1e9]), np.array([0.0])),))
        return cls(rig, frame.pivot, (), still(frame.neutral_right), still(frame.home_left),
                   zero, zero, (params.wrist_follow, params.wrist_lag_s),
                   idle_from=idle_from, idle=(params.idle, frame.arm))

    def appended(self, *plans: SegmentPlan) -> MotionPlan:
        """This plan with more segments, in order; each rules from its parts'
        starts on. Made once, however many: a plan's derived tables cover
        every segment."""
        if not plans:
            return self
        right, left, nod, sway = self.right, self.left, self.nod, self.sway
        for plan in plans:
            left = left.appended(_joined(left, plan.left)) if len(plan.left) else left
            right, nod, sway = right.appended(plan.right), nod.appended(plan.nod), \
                sway.appended(plan.sway)
        last = plans[-1].params
        return MotionPlan(self.rig, self.pivot, self.plans + plans, right, left, nod, sway,
                          (last.wrist_follow, last.wrist_lag_s),
                          idle_from=self.idle_from, idle=(last.idle, self.idle[1]))

    def with_parts(self, right: Pieces | None, nod: Extremes | None, sway: Extremes | None,
                   left: Pieces | None = None, keep_from: float = -math.inf,
                   lift: Extremes | None = None) -> MotionPlan:
        """This plan with parts that rule from their starts on (the reactive
        performer's re-plans, live/motion/reactive.py), the parts over before
        ``keep_from`` dropped."""
        def add(line: Timeline, part: Any) -> Timeline:
            return (line if part is None else line.appended(part)).since(keep_from)
        lifted = self.lift
        if lift is not None:
            lifted = Timeline((lift,)) if lifted is None else add(lifted, lift)
        return MotionPlan(self.rig, self.pivot, self.plans, add(self.right, right),
                          add(self.left, left), add(self.nod, nod), add(self.sway, sway),
                          self.follow, lifted, self.idle_from, self.idle)

    def since(self, t: float) -> MotionPlan:
        """Drop the oldest segment plans whose every part is over or superseded
        by ``t`` (for a long live run); samples at ``t`` and later are unchanged."""
        drop = 0
        for k in range(len(self.plans) - 1):
            nxt = self.plans[k + 1]
            if max(nxt.right.start, nxt.nod.start, nxt.sway.start) <= t \
                    and self.plans[k].left.end <= t:
                drop = k + 1
            else:
                break
        if not drop:
            return self
        return MotionPlan.empty(self.rig, self.plans[drop].params, self.idle_from).appended(
            *self.plans[drop:])

    def resume_state(self, state: MotionState, now: float) -> MotionState:
        """``state`` moved to ``now`` when the next segment comes late (the
        clock already runs on this plan's provisional tail): the next part then
        starts where the body is now, so there is no jump."""
        rhythm = state.rhythm
        if now <= state.time_s:
            if rhythm.sway_s >= now and rhythm.nod_up_s >= now:
                return state
            # In time for the hand, not for the head and torso: their last
            # extreme has passed and this plan's tail has moved on from it (the
            # torso settling upright), so they set off from where they are now.
            return replace(state, rhythm=self._rhythm_from(rhythm, now))
        if state.hand is None and not self.plans:
            # Nothing planned yet: the part sets off from the ready pose as it
            # would offline, only not before ``now``.
            return replace(state, time_s=now, rhythm=self._rhythm_from(rhythm, now))
        hand = np.array(self.right.sample_one(now))
        return replace(state, time_s=now, hand=hand, leave=Leave.straight(),
                       start=Start.FROM_REST, at_beat=False, rhythm=self._rhythm_from(rhythm, now))

    def _rhythm_from(self, rhythm: RhythmState, now: float) -> RhythmState:
        """The nods and sway resumed at ``now``, from the angle this plan shows then."""
        if rhythm.sway_s < now:
            rhythm = replace(rhythm, sway_s=now, sway_value=self.sway.sample_one(now))
        return replace(rhythm, nod_up_s=max(rhythm.nod_up_s, now))

    def kernel_args(self) -> tuple[Any, ...]:
        """The arrays and scalars ``sampling.plan_rows_into`` reads, in its
        order."""
        return self._args

    def limb_table(self) -> tuple[np.ndarray, np.ndarray]:
        """What the limb layers read (live/motion/layers.py): the segments'
        starts (S,) and one row per segment of LIMB_COLUMNS (S, 11); a plan
        with no segments has one row of the defaults starting at +inf (it
        never rules; its settings apply)."""
        return self._limbs

    def sample(self, t: float) -> BodyTargets:
        """Body targets at one time (the live path)."""
        rows = self.sample_rows(t)
        return BodyTargets(rows[0], rows[1], rows[2], rows[3], rows[4:6])

    def sample_rows(self, t: float) -> np.ndarray:
        """One frame's targets (6, 3): the right and left wrist targets, the
        torso (0, 0, roll), the head (nod, 0, 0) and the two hands' leads
        (live/body/ik.py solve_pose_rows takes them as they are). The kernel
        ``sample_many`` loops over (sampling.plan_rows_into)."""
        return sampling.plan_rows_many(np.array([t], dtype=float), *self._args)[0]

    def sample_many(self, times: np.ndarray) -> BodyTargets:
        """Body targets (..., 3) at many times at once (offline). Each hand
        leads toward where its motion of a lag ago would have carried it:
        2 p(t - lag) - p(t - 2 lag) - p(t), zero at steady speed (relaxed in
        legato), onward just after a sudden stop (the follow-through of an
        ictus), trailing as the hand speeds up."""
        times = np.asarray(times, dtype=float)
        flat = np.ascontiguousarray(times.reshape(-1))
        rows = sampling.plan_rows_many(flat, *self._args)
        rows = rows.reshape(times.shape + (6, 3))
        return BodyTargets(rows[..., 0, :], rows[..., 1, :], rows[..., 2, :], rows[..., 3, :],
                           rows[..., 4:6, :])

    def world_right(self, times: np.ndarray, idle: np.ndarray | None = None) -> np.ndarray:
        """The planned right wrist (character frame, before the sway turn-back),
        the idle's breath included."""
        times = np.asarray(times, dtype=float)
        right = self.right.sample(times)
        if self.lift is not None:
            right[..., 1] += self.lift.sample(times)
        idle = self.idle_many(times) if idle is None else idle
        right[..., 1] += idle[..., 0]
        right[..., 2] += idle[..., 1]
        return right

    def idle_many(self, times: np.ndarray) -> np.ndarray:
        """The idle's (rise, forward, head, roll) at ``times`` (..., 4)."""
        return idle_many(self.still(), times, *self.idle)

    def keyframes(self) -> list[dict[str, Any]]:
        return [k for p in self.plans for k in p.keyframe_records()]


# the limb table's columns (MotionPlan.limb_table; live/motion/layers.py reads them by index)
LIMB_COLUMNS = ("start_s", "end_s", "hand_grip", "level", "hand_firm", "nod_deg", "weight_side",
                "hip_shift", "knee_dip", "hands", "legs")


def _limb_row(start_s: float, end_s: float, params: MotionParams, level: float,
              side: float) -> list[float]:
    return [start_s, end_s, params.hand_grip, level, params.hand_firm, params.nod_deg, side,
            params.hip_shift, params.knee_dip, float(params.hands), float(params.legs)]


def _joined(line: Timeline, part: Pieces) -> Pieces:
    """``part`` made continuous: each piece sets off from where the hand is
    when it begins (where ``line`` has it, for the first; where the piece
    before has it, for the rest). A segment's left-hand gestures are planned
    from home, but a gesture may still be out when the next begins (a long
    note's extension, a mirrored climax over the segment's end, overlapping
    marks), and a switch must not jump."""
    hx, hy, hz = line.sample_one(part.start)
    ctrl = sampling.joined_controls(part.t0, part.dur, part.ctrl, part.prof, part.arc, hx, hy, hz,
                                    JOIN_TOL)
    if np.array_equal(ctrl, part.ctrl):
        return part
    return Pieces(part.t0, part.dur, ctrl, part.prof, ctrl[0, 0])
