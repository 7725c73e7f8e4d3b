"""The reactive performer (docs/DESIGN.md §3.4): a live player followed a short
look-ahead behind, each note played as it begins.

The same interface as ``Performer`` (the daemon cannot tell them apart), the
same tracker, segmenter and params; what differs is when notes are taken and
how they are planned:

    advance(now)   notes begun by now (``NoteTracker.onsets``) -> follow.play_note,
                   each re-planning the right hand, head and torso from the
                   body's state at the render clock; notes once final -> the
                   online segmenter, whose segments only set the expected
                   sweep length (it runs ``SEGMENTER_LAG_S`` behind, where its
                   commits are near the offline ones)
    a long note    the left hand extends once the note has sounded ``long_note``
                   sixteenths, and comes home when it ends

Cues (``/live/note``, ``/live/beat``) are posted as each note arrives, due at
its onset on the render clock.
"""
from __future__ import annotations

import collections
import logging
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from live.body.rig import Rig
from live.midi.notes import NOTES_OFF_CONTROLS
from live.motion.expression import NO_LEVEL, Expression, expression, shaped, varied
from live.motion.params import AutoParams, MotionParams
from live.motion.reach import body_frame, left_extended
from live.motion.reactive import (
    MIN_APPROACH_S,
    FollowState,
    beat_grid,
    eased_place,
    expected_length,
    key_time,
    level_speed,
    play_note,
    rest,
    to_ready,
)
from live.motion.speed_profiles import End, Start, profile
from live.motion.style import StyleState, styled
from live.motion.timeline import Pieces, make_pieces
from live.runtime.performer import Event, Performer, PerformerSpec
from live.segmentation.dp import Segment

log = logging.getLogger(__name__)

SEGMENTER_LAG_S = 4.0      # the background segmenter's own look-ahead
SEGMENT_MEMORY = 9         # recent segment starts the expected sweep length is the median of
ONSET_MEMORY = 17          # recent onsets, for the expectation before any segment
FIRST_SWEEP_S = 2.0        # ... and before three notes
FOLD_S = 0.06              # a note this soon after the last one played is folded into it
VELOCITY_DT = 1.0 / 240.0  # the hand's velocity is read over this step of the plan
LIVE_LOOKAHEAD_S = 0.1     # run --follow live without --lookahead
KEEP_PAST_S = 3.0          # plan history behind the render clock: a part per note, so only the
                           # view's trail (view/feed.py TRAIL_S) and a margin, not the score planner's 6 s
KEYFRAME_MEMORY = 4096     # what was played, kept for replays and benchmarks
LIVE_BELOW_S = 4.0         # live.follow auto: a look-ahead shorter than this follows live (docs/DESIGN.md 3.4)


def follows_live(config: Mapping[str, Any], lookahead_s: float) -> bool:
    """Whether ``live.follow`` (and, for ``auto``, the look-ahead) asks for this performer."""
    follow = config["live"]["follow"]
    return follow == "live" or (follow == "auto" and lookahead_s < LIVE_BELOW_S)


class ReactivePerformer(Performer):
    def __init__(self, spec: PerformerSpec, rig: Rig, config: Mapping[str, Any],
                 lookahead_s: float, fixed_bpm: float | None = None,
                 tempo_auto: bool = False) -> None:
        super().__init__(spec, rig, config, lookahead_s, fixed_bpm, tempo_auto)
        self.follow_state = FollowState()
        self.speed_max = float(config["live"]["follow_speed_max"])
        self._segment_starts: collections.deque[float] = collections.deque(maxlen=SEGMENT_MEMORY)
        self._onsets: collections.deque[float] = collections.deque(maxlen=ONSET_MEMORY)
        self._beats: collections.deque[float] = collections.deque(maxlen=ONSET_MEMORY)
        self._coast_s = float("-inf")            # when the hand leaves the last keyframe
        self._part_s = float("-inf")             # when the last re-plan took over (parts stay in order)
        self._left_out: float | None = None       # onset of the long note the left hand stresses
        self._stopped_s: float | None = None      # All Notes Off heard then
        # the running sweep's notes, loudness level and the params its level gave
        self._sweep_notes: list[Any] = []
        self._level = self._level_mean = NO_LEVEL
        self._sweep_params = self.motion
        self._sweep_speed = self.speed_max
        self._sweep_sizing: tuple[Expression | None, int] = (None, 0)
        # the auto style as the committed segments read (they lag SEGMENTER_LAG_S behind)
        self._style_state = StyleState()
        self._style_values: dict[str, float] = {}
        # what was played: (onset, keyframe time, point, pitch, is_beat, sweep)
        self.keyframes: collections.deque[tuple[Any, ...]] = collections.deque(maxlen=KEYFRAME_MEMORY)

    # --- the worker thread ---------------------------------------------------

    def feed(self, t: float, msg: Any) -> None:
        super().feed(t, msg)
        if msg.type == "control_change" and msg.control in NOTES_OFF_CONTROLS \
                and msg.channel == self.spec.melody:
            self._stopped_s = t

    def advance(self, now: float) -> list[Segment]:
        self._time_passes(now)
        render = now - self.lookahead_s
        for note in self.tracker.onsets(now):
            if note.is_rest:
                self.follow_state = rest(self.follow_state)
            else:
                self._play(note, render)
        if self._stopped_s is not None:
            self._to_ready(render)
        self._left_hand(now, render)
        committed: list[Segment] = []
        for note in self.tracker.advance(now):
            self.notes_seen += 1
            committed += self.segmenter.push(note)
        committed += self.segmenter.force(now - max(SEGMENTER_LAG_S, self.lookahead_s),
                                          at_rest=self.tracker.idle)
        self._learn(committed)
        return committed

    def due_s(self) -> float:
        """When time alone next brings work (see ``Performer.due_s``): a note
        whose chord and beat windows close, or the left hand's cue for a
        note that has sounded long enough, or the lead's next release."""
        due = min(self.tracker.onset_due_s(), self.lead.due_s())
        sounding = self.tracker.sounding_since()
        if sounding is not None and self._left_out is None:
            due = min(due, sounding + self.motion.long_note * self.tracker.sixteenth_s)
        return due

    def finish(self, now: float) -> list[Segment]:
        self._time_passes(now)
        render = now - self.lookahead_s
        for note in self.tracker.onsets(float("inf")):
            if not note.is_rest:
                self._play(note, render)
        committed: list[Segment] = []
        ended = render
        for note in self.tracker.flush(now):
            self.notes_seen += 1
            ended = max(ended, note.end_s)
            committed += self.segmenter.push(note)
        committed += self.segmenter.flush()
        self._learn(committed)
        if self._left_out is not None:
            self._left_home(render)
        self._stopped_s = ended                  # the music is over: to the ready pose
        self._to_ready(render)
        return committed

    @property
    def render_end_s(self) -> float:
        """When the last planned motion (the way back to the ready pose) is over."""
        plan = self.plan
        ends = [part.end for part in (plan.right.parts[-1], plan.left.parts[-1])
                if isinstance(part, Pieces)]
        return max(ends, default=float("-inf"))

    def _to_ready(self, render: float) -> None:
        """All Notes Off at ``_stopped_s`` (shown then, on the render clock)."""
        assert self._stopped_s is not None
        start = max(render, self._stopped_s, self._part_s)
        self._stopped_s = None
        plan = self.plan
        hand = np.array(plan.right.sample_one(start))
        velocity = (hand - np.array(plan.right.sample_one(start - VELOCITY_DT))) / VELOCITY_DT
        pieces, self.follow_state = to_ready(start, hand, velocity, self.follow_state,
                                             body_frame(self.rig, self.motion), self.motion)
        self._part_s = self._coast_s = start
        self.plan = plan.with_parts(pieces, None, None, keep_from=render - KEEP_PAST_S)

    def _learn(self, segments: list[Segment]) -> None:
        for segment in segments:
            self._segment_starts.append(segment.start_s)
            self.last_segment = segment
            _, self._style_state, style = styled(self.motion, self._style_state, segment.notes,
                                                 segment.start_s, segment.end_s)
            self._style_values = dict(style.values) if style is not None else {}

    def _played(self) -> MotionParams:
        """The params notes are played with: under auto, the style the music so
        far asks for (but for keys set live since)."""
        if not isinstance(self.motion, AutoParams) or not self._style_values:
            return self.motion
        values: dict[str, Any] = {k: v for k, v in self._style_values.items()
                                  if k not in self.motion.pinned}
        return replace(self.motion, **values)

    def _sized(self, expr: Expression | None, index: int) -> tuple[MotionParams, float]:
        """The params and speed limit of a sweep at ``expr``'s level (None:
        opened from rest, the unscaled ones), the ``index``-th of the piece."""
        base = self._played()
        if expr is None:
            return base, self.speed_max
        return (eased_place(self._sweep_params, varied(shaped(base, expr), index)),
                level_speed(self.speed_max, expr.level, base))

    def set_config(self, config: Mapping[str, Any], live: bool = False) -> None:
        """As the score performer's; the sweep being played takes the new
        values at once (at its own level), not only from the next sweep."""
        super().set_config(config, live)
        self.speed_max = float(config["live"]["follow_speed_max"])
        self._sweep_params, self._sweep_speed = self._sized(*self._sweep_sizing)
        # re-plans add parts to the plan, not segments: what a segment's params
        # would bring to it (the wrists' follow-through, the idle) comes here
        m = self.motion
        self.plan = replace(self.plan, follow=(m.wrist_follow, m.wrist_lag_s),
                            idle=(m.idle, self.plan.idle[1]))

    def _play(self, note: Any, render: float) -> None:
        try:
            self._place(note, render)
        except Exception:  # noqa: BLE001 - the show goes on: the hand keeps its last plan
            log.exception("the note at %.3f s could not be planned; the hand goes on as planned",
                          note.onset_s)
            if self.on_events is not None:
                self.on_events()

    def _place(self, note: Any, render: float) -> None:
        self.events.append(Event(note.onset_s, "note", (note.pitch, note.intensity,
                                                        note.duration_s)))
        if note.is_beat:
            self.events.append(Event(note.onset_s, "beat", ()))
        if note.onset_s - self.follow_state.last_onset_s < FOLD_S and not note.is_beat:
            # a grace note or a run faster than the eye: folded into the note before
            # (its cue goes out; the hand does not re-plan for it)
            if self.on_events is not None:
                self.on_events()
            return
        self._onsets.append(note.onset_s)
        if note.is_beat:
            self._beats.append(note.onset_s)
        plan = self.plan
        # keyframes already planned are kept: the part starts where the hand
        # leaves the last one (a beat's hold cut short for a note right after it)
        now = max(render, min(self._coast_s, note.onset_s - MIN_APPROACH_S), self._part_s)
        hand = np.array(plan.right.sample_one(now))
        velocity = (hand - np.array(plan.right.sample_one(now - VELOCITY_DT))) / VELOCITY_DT
        ahead = np.array(plan.right.sample_one(key_time(note, now)))
        expect = expected_length(list(self._segment_starts), list(self._onsets), FIRST_SWEEP_S)
        # A sweep this note opens is sized by the level of the one it ends and
        # of this note: what a segment's own notes are offline (expression.py),
        # known here only as far as it has been played.
        # A sweep opened from rest keeps the ready pose's plane: the hand has
        # only the look-ahead to reach its first note, and the level of one
        # note is not yet the music's.
        base = self._played()
        heard = (*self._sweep_notes, note)
        expr = expression(heard, heard[0].onset_s, note.onset_s + expect, self._level,
                          self._level_mean, base)
        state = self.follow_state
        from_rest = state.sweep is None or \
            note.onset_s - state.last_onset_s > base.neutral_gap_s
        sizing = (None if from_rest else expr, state.sweeps)
        turn_params, turn_speed = self._sized(*sizing)
        step, self.follow_state = play_note(
            note, now, hand, velocity, ahead, plan.nod.sample_one(now),
            plan.sway.sample_one(now), self.follow_state,
            expect, self.segmenter.params.max_notes, self._sweep_speed,
            body_frame(self.rig, self._sweep_params), self._sweep_params,
            beat_grid(list(self._beats), key_time(note, now)),
            plan.lift.sample_one(now) if plan.lift is not None else 0.0,
            turn=(turn_params, body_frame(self.rig, turn_params), turn_speed))
        if step.turned:
            self._sweep_params, self._sweep_speed = turn_params, turn_speed
            self._sweep_sizing = sizing
            self._level, self._level_mean = expr.level, expr.mean
            self._sweep_notes = [note]
            self.events.append(Event(note.onset_s, "segment",
                                     (self.segments_planned, 0, expect)))
            self.segments_planned += 1
        else:
            self._sweep_notes.append(note)
        self._coast_s = step.coast_s
        self._part_s = now
        self.keyframes.append((note.onset_s, step.keyframe_s, tuple(step.keyframe.tolist()),
                               note.pitch, note.is_beat, self.segments_planned - 1))
        self.plan = plan.with_parts(step.right, step.nod, step.sway,
                                    keep_from=render - KEEP_PAST_S, lift=step.lift)
        if self.on_events is not None:
            self.on_events()

    # --- the left hand: long notes, as soon as they are long ---------------------

    def _left_hand(self, now: float, render: float) -> None:
        sounding = self.tracker.sounding_since()
        if self._left_out is not None and sounding != self._left_out:
            self._left_home(render)
        if sounding is None or self._left_out is not None:
            return
        long_s = self.motion.long_note * self.tracker.sixteenth_s
        if now - sounding >= long_s:
            self._left_out = sounding
            frame = body_frame(self.rig, self.motion)
            self._left_move(render, left_extended(frame, self.motion, 0.8))

    def _left_home(self, render: float) -> None:
        self._left_out = None
        self._left_move(render, body_frame(self.rig, self.motion).home_left)

    def _left_move(self, render: float, target: np.ndarray) -> None:
        plan = self.plan
        start = max(render, plan.left.starts[-1] if plan.left.starts else render)
        here = np.array(plan.left.sample_one(start))
        ease = self.motion.left_ease_s
        ctrl = np.stack([here, here + (target - here) / 3.0, target - (target - here) / 3.0,
                         target])[None]
        calm = np.array([profile(Start.FROM_REST, End.SETTLE)])
        piece = make_pieces([start], [start + ease], ctrl, calm, here)
        self.plan = plan.with_parts(None, None, None, left=piece,
                                    keep_from=render - KEEP_PAST_S)
