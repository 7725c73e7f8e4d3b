"""One avatar's pipeline, clock-free (docs/DESIGN.md §3.2, §7): messages in, a motion
plan out, sampled by render time.

    feed(t, msg)       every stamped message (the worker thread)
    advance(now)       final notes -> online segmenter -> committed segments
                       -> planned; forces a commit when the render clock
                       (now - look-ahead) reaches uncommitted notes
    pose_at(r)         the solved pose at render time r (the frame thread)

The plan is an immutable ``MotionPlan`` replaced whole on each commit, so the
frame thread reads a consistent snapshot without a lock.
"""
from __future__ import annotations

import collections
import dataclasses
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from live.body.ik import solve_pose_rows
from live.body.rig import DEFAULT_RIG, Pose, Rig
from live.config.sections import MidiSection
from live.midi.lead import Followed, LiveLead
from live.midi.notes import Note, retune_tracker, tracker_from_config
from live.midi.tempo import WINDOW_S as TEMPO_WINDOW_S
from live.motion.face import Face, FaceTrack, eye_point, face_at
from live.motion.layers import with_limbs
from live.motion.motion_plan import MotionPlan, MotionState
from live.motion.params import AUTO_PRESET, AutoParams, MotionParams, following
from live.motion.planner import part_start, plan_segment
from live.runtime.handover import Handover, Rows
from live.segmentation.dp import Segment
from live.segmentation.objective import SegmentParams
from live.segmentation.online import OnlineSegmenter

log = logging.getLogger(__name__)

PLAN_MARGIN_S = 0.05   # commit a segment this long before the render clock reaches it
KEEP_PAST_S = 6.0      # plan history kept behind the render clock: the view's trail (view/feed.py TRAIL_S) and more
LATE_LEAD_S = 0.4      # a forced commit waits until this long before its segment's first note ...
SILENT_S = 2.0         # ... unless the input has been silent this long after the last note heard
MAX_EVENTS = 4096      # musical events of planned segments not yet handed to the sinks


@dataclass(frozen=True, slots=True)
class Event:
    """A musical moment for the plain OSC sink, due at render time ``t`` (the
    note's own time: the render clock runs a look-ahead behind the input)."""

    t: float
    kind: str            # "note", "beat", "segment"
    args: tuple


@dataclass(frozen=True, slots=True)
class PerformerSpec:
    name: str
    melody: int | None              # mido channel 0-15; None: every channel
    rhythm: int | None              # mido channel; None: beats from MIDI clock
    rig: str = DEFAULT_RIG
    preset: str | None = None
    vmc: tuple[str, int] | None = None
    osc: tuple[str, int] | None = None


class Performer:
    def __init__(self, spec: PerformerSpec, rig: Rig, config: Mapping[str, Any],
                 lookahead_s: float, fixed_bpm: float | None = None,
                 tempo_auto: bool = False) -> None:
        self.spec = spec
        self.rig = rig
        self.lookahead_s = lookahead_s
        melody = spec.melody if spec.melody is not None else 0
        self.tracker = tracker_from_config(config, melody, spec.rhythm, fixed_bpm, tempo_auto)
        # the melody's long silences led by another part (docs/MOTION.md "Never frozen")
        self.lead = LiveLead(melody, MidiSection.from_config(config).follow_gap_s)
        self._heard_s = -math.inf          # the latest input time seen
        self.segmenter = OnlineSegmenter(SegmentParams.from_config(config))
        self.motion = MotionParams.from_config(config, spec.preset)
        self._motion_section = dict(config["motion"])  # what ``motion`` was last set from
        self.state = MotionState()
        # still until the show starts (the first advance), then idle whenever nothing plays
        self.plan = MotionPlan.empty(rig, self.motion, idle_from=math.inf)
        # the face (live/motion/face.py): one phrase per planned segment, seeded as the variation
        self.face = FaceTrack(seed=self.motion.variation_seed)
        self._eye = eye_point(rig)
        self.events: collections.deque[Event] = collections.deque(maxlen=MAX_EVENTS)
        self.handover = Handover()   # the frame thread's: a plan that came late, eased in
        self.notes_seen = 0
        self.segments_planned = 0
        self.last_segment: Segment | None = None
        # The show's first notes while the player's tempo is being heard
        # (``_timed``); None once they have gone on.
        self._unsettled: list[Note] | None = []
        # Called with nothing once a committed segment's cues are in ``events``,
        # before the segment is planned: its cues go out on time however long
        # planning takes (the daemon hands them to the sinks from here).
        self.on_events: Callable[[], None] | None = None

    # --- the worker thread ---------------------------------------------------

    def feed(self, t: float, msg: Any) -> None:
        self._heard_s = max(self._heard_s, t)
        for stamp, message in self.lead.feed(t, msg):
            self.tracker.feed(stamp, message)

    def _time_passes(self, now: float) -> None:
        """What ``now`` alone brings: the show's start (the body may idle from
        then on) and what the live lead releases."""
        if self.plan.idle_from == math.inf:
            self.plan = self.plan.idling_from(now)
            self.face = dataclasses.replace(self.face, origin=now)   # its cells count from here too
        self._heard_s = max(self._heard_s, now)
        for stamp, message in self.lead.advance(now):
            self.tracker.feed(stamp, message)

    @property
    def plan(self) -> MotionPlan:
        return self._motion_plan

    @plan.setter
    def plan(self, plan: MotionPlan) -> None:
        plan.still()    # where the body idles, worked out here on the worker, not in a frame
        self._motion_plan = plan

    @property
    def followed(self) -> tuple[Followed, ...]:
        """Where another part led while the melody rested (input times), so far."""
        return self.lead.followed(self._heard_s)

    def advance(self, now: float) -> list[Segment]:
        """Take what became final by ``now``; return the segments planned."""
        self._time_passes(now)
        planned: list[Segment] = []
        render = now - self.lookahead_s
        for note in self._timed(self.tracker.advance(now), now):
            for segment in self.segmenter.push(note):
                self._plan(segment, render)
                planned.append(segment)
        pending = self.segmenter.pending
        while pending:
            # Rule (b) of docs/DESIGN.md §3.2: the next segment is forced when
            # its part must set off, from the last keyframe of the one before
            # or an ease before its first note from rest, but not before
            # LATE_LEAD_S before that note.
            due = self._commit_due(pending)
            if render + PLAN_MARGIN_S < due:
                # Forced at the part's start, the segment would be cut from what
                # was heard by then (after a long note, only it is final): at 4 s
                # the demo played 22 segments where offline has 17. Waiting
                # until LATE_LEAD_S before its first note the segmenter hears
                # more; the part then sets off from where the body is (19).
                break
            segment = self.segmenter.commit_first(at_rest=self.tracker.idle)
            self._plan(segment, render)
            planned.append(segment)
            pending = self.segmenter.pending
        return planned

    def _timed(self, notes: list[Note], now: float) -> list[Note]:
        """The final notes to segment now. While the tempo is heard from the
        onsets (``--tempo auto``, no clock) the show's first notes wait, as
        long as the look-ahead allows and at most the estimator's window:
        then their sixteenths are counted again at what all the onsets heard
        by then say, not at the 120 bpm default or a guess from the first
        three or four (docs/DESIGN.md §1)."""
        self.notes_seen += len(notes)
        held = self._unsettled
        if held is None:
            return notes
        held += notes
        if not held:
            return []
        render = now - self.lookahead_s
        if (self.tracker.hears_tempo and now < held[0].onset_s + TEMPO_WINDOW_S
                and render + PLAN_MARGIN_S < self._commit_due(tuple(held))):
            return []
        self._unsettled = None
        return [self.tracker.retimed(note) for note in held]

    def due_s(self) -> float:
        """When (on the input clock) ``advance`` next has work that time alone
        brings: the first pending segment's commit, as ``advance`` decides it;
        inf if nothing waits; and when the lead (another part leading while
        the melody rests) next releases notes. The worker sleeps until then or
        the next message."""
        lead = self.lead.due_s()
        held = self._unsettled
        if held:
            return min(lead, held[0].onset_s + TEMPO_WINDOW_S,
                       self._commit_due(tuple(held)) - PLAN_MARGIN_S + self.lookahead_s)
        pending = self.segmenter.pending
        if not pending:
            return lead
        return min(lead, self._commit_due(pending) - PLAN_MARGIN_S + self.lookahead_s)

    def _commit_due(self, pending: tuple[Note, ...]) -> float:
        """When the next pending segment must be committed: when its part sets
        off; but a commit forced while notes may still come waits until
        LATE_LEAD_S before its first note. Once the input has been silent for
        SILENT_S after the last pending note, waiting would bring nothing: the
        segmenter's first segment is what the offline DP makes of those notes,
        and its part sets off on time, as offline."""
        start = part_start(pending[0].onset_s, self.state, self.motion)
        if self.tracker.idle and self._heard_s - pending[-1].end_s >= SILENT_S:
            return start
        return max(start, pending[0].onset_s - LATE_LEAD_S)

    def finish(self, now: float) -> list[Segment]:
        """End of input: close what sounds, commit and plan everything left."""
        self._time_passes(now)
        committed: list[Segment] = []
        notes = self.tracker.flush(now)
        self.notes_seen += len(notes)
        if self._unsettled is not None:      # the input ended while the first notes waited
            notes = [self.tracker.retimed(note) for note in (*self._unsettled, *notes)]
            self._unsettled = None
        for note in notes:
            committed += self.segmenter.push(note)
        committed += self.segmenter.flush()
        for segment in committed:
            self._plan(segment, now - self.lookahead_s)
        return committed

    def _plan(self, segment: Segment, render: float) -> None:
        self.events.append(Event(segment.start_s, "segment",
                                 (self.segments_planned, segment.end - segment.start,
                                  segment.end_s - segment.start_s)))
        for note in segment.notes:
            if note.is_rest:
                continue
            self.events.append(Event(note.onset_s, "note",
                                     (note.pitch, note.intensity, note.duration_s)))
            if note.is_beat:
                self.events.append(Event(note.onset_s, "beat", ()))
        if self.on_events is not None:
            self.on_events()
        state = self.plan.resume_state(self.state, render)  # a late segment starts from here
        segment_plan, self.state = plan_segment(segment, state, self.motion, self.rig,
                                                index=self.segments_planned)
        plan = self.plan
        if plan.plans and render - KEEP_PAST_S > plan.plans[0].end_s:
            plan = plan.since(render - KEEP_PAST_S)
        self.plan = plan.appended(segment_plan)
        self.face = self.face.since(render - KEEP_PAST_S).appended(
            segment.notes, segment_plan.start_s, segment_plan.end_s, segment_plan.level,
            segment_plan.params)
        self.segments_planned += 1
        self.last_segment = segment

    def set_config(self, config: Mapping[str, Any], live: bool = False) -> None:
        """New parameters: segment params for what is not committed, motion
        params from the next planned segment on.

        ``live``: a control change (``control.apply_param`` / ``apply_preset``,
        which writes a preset's values into the motion section): only the motion
        keys whose value changed change. Else a reloaded file: the motion is
        rebuilt as at start, this performer's own preset laid over it again.
        Rebuilding on a live change, as before, laid ``motion.preset`` over the
        section again, which undid every later change to a key the preset sets
        (``/live/preset jazz`` then ``/live/param/l1 0.5`` was logged as set and
        left l1 at jazz's 0.3), and passing no preset dropped a performer's own
        (``--preset``) at the first change of anything (tests/test_performer.py)."""
        self.segmenter.set_params(SegmentParams.from_config(config))
        section = dict(config["motion"])
        if live:
            fields = {f.name for f in dataclasses.fields(MotionParams)}
            changed = {k: v for k, v in section.items()
                       if k in fields and self._motion_section.get(k) != v}
            if changed:   # (to or from auto: its anchors from the presets, or dropped)
                motion = following(self.motion.with_overrides(**changed), config)
                if isinstance(motion, AutoParams) and self.motion.preset == AUTO_PRESET:
                    motion = motion.pinning(changed)   # a knob under auto: the blend leaves it
                self.motion = motion
        else:
            self.motion = MotionParams.from_config(config, self.spec.preset)
        self._motion_section = section
        retune_tracker(self.tracker, config)
        self.lead.gap_s = MidiSection.from_config(config).follow_gap_s

    # --- the frame thread ----------------------------------------------------

    def pose_at(self, render_s: float) -> Pose:
        """The frame's pose: the IK of its targets, the fingers and legs laid on
        (live/motion/layers.py, as the offline render does)."""
        rows = self.rows_at(render_s)
        return self.limbs_at(render_s, rows, solve_pose_rows(self.rig, rows))

    def limbs_at(self, render_s: float, rows: Rows, pose: Pose) -> Pose:
        """``pose`` (the IK of ``rows``) with the fingers and legs of ``render_s``."""
        return with_limbs(self.rig, self.plan, render_s, pose, rows[3][0])

    def rows_at(self, render_s: float) -> Rows:
        """The frame's targets at render time ``render_s`` (``pose_at`` before the IK)."""
        return self.handover.rows(self.plan, render_s)

    def face_at(self, render_s: float) -> Face:
        """The face at render time ``render_s``: what ``face_at`` gives of the
        track and plan as planned so far (an offline render's, by construction)."""
        plan = self.plan
        return face_at(self.face, render_s, _right_hand(plan), self._eye, plan.still(),
                       plan.idle[0])

    def pose_of(self, rows: Rows) -> Pose:
        return solve_pose_rows(self.rig, rows)

    def ready_rows(self) -> Rows:
        """The ready pose's targets (``rest_pose`` before the IK)."""
        return MotionPlan.empty(self.rig, self.motion, math.inf).sample_rows(0.0)

    def rest_pose(self) -> Pose:
        """The ready pose (arms down), what a stopped show leaves on screen:
        still, not breathing (it is the last frame a receiver holds)."""
        rows = self.ready_rows()
        empty = MotionPlan.empty(self.rig, self.motion, math.inf)
        return with_limbs(self.rig, empty, 0.0, self.pose_of(rows), rows[3][0])

    def take_events(self) -> list[Event]:
        """The musical events of the segments planned since the last call, in
        order; each is due at render time ``t`` (wall time ``t + lookahead``)."""
        out = list(self.events)
        self.events.clear()
        return out

    @property
    def render_end_s(self) -> float:
        """When the plan's last motion (the tail to the ready pose) is over."""
        if not self.plan.plans:
            return float("-inf")
        last = self.plan.plans[-1]
        return last.end_s + self.motion.ease_s


def _right_hand(plan: MotionPlan) -> Callable[[float], tuple[float, float, float]]:
    """The leading hand's target at a time (what the eyes glance at)."""
    return lambda t: plan.sample_rows(t)[0]
