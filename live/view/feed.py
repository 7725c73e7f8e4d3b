"""What the window shows of a running daemon: ``ViewState`` snapshots built on
demand (pull, on the view's thread) from the latest frame the first performer
handed this feed (it is one of that performer's sinks) and a ``DaemonSnapshot``
(its immutable plan, the clock's counters), so drawing adds nothing to the
frame clock but one reference stored per frame."""
from __future__ import annotations

import bisect
from typing import TYPE_CHECKING

import numpy as np

from live.motion.keyframes import Kind
from live.motion.params import preset_names
from live.output.sink import Cue, FeedStats, Frame
from live.view.params import gui_params
from live.view.state import EMPTY_STATE, NO_POINTS, ViewState

if TYPE_CHECKING:
    from live.runtime.daemon import Daemon

TRAIL_S = 2.0          # the right hand's trail, seconds behind the render clock
TRAIL_POINTS = 60
PATH_POINTS = 90


class ViewFeed:
    """The window's sink: keeps the latest frame of the daemon's first performer."""

    name = "view"

    def __init__(self, daemon: Daemon) -> None:
        self._snapshot = daemon.snapshot
        self._frame: Frame | None = None    # replaced whole by the frame thread
        self._submitted = 0
        self.seq = 0
        daemon.attach(self)

    # --- the sink side (the frame and worker threads) -----------------------------

    def submit(self, frame: Frame, at: float | None = None) -> None:
        self._frame = frame
        self._submitted += 1

    def post(self, cue: Cue, at: float | None = None) -> None:
        """The window reads beats and segments from the plan itself."""

    def stats(self) -> FeedStats:
        return FeedStats(self.name, self._submitted)

    def close(self) -> None:
        """Nothing to release: the window closes on its own thread."""

    # --- the view side --------------------------------------------------------------

    def state(self) -> ViewState:
        frame = self._frame
        if frame is None:
            return EMPTY_STATE
        snap = self._snapshot()
        performer = snap.performers[0]
        render = frame.render_s
        plan = performer.plan
        trail = plan.world_right(np.linspace(render - TRAIL_S, render, TRAIL_POINTS))
        starts = [p.start_s for p in plan.plans]
        k = bisect.bisect_right(starts, render) - 1       # the segment being played
        path = boundaries = None
        if plan.plans:
            upto = plan.plans[min(len(plan.plans) - 1, max(k, 0) + 1)].end_s
            if upto > render:
                path = plan.world_right(np.linspace(render, upto, PATH_POINTS))
                ahead = [s for s in starts if render < s <= upto]
                boundaries = plan.world_right(np.array(ahead)) if ahead else None
        beats = [t for p in plan.plans[max(0, k - 1):k + 1]
                 for t, kind in zip(p.keyframes.times, p.keyframes.kinds, strict=True)
                 if kind == Kind.BEAT and t <= render]
        clock = snap.clock
        source = snap.source
        self.seq += 1
        return ViewState(
            rig=performer.rig, pose=frame.pose, face=frame.face, time_s=render,
            trail=trail, path=NO_POINTS if path is None else path,
            boundaries=NO_POINTS if boundaries is None else boundaries,
            last_beat_s=beats[-1] if beats else None,
            tempo_bpm=performer.tempo_bpm,
            segment=plan.plans[k].index if k >= 0 else None,
            late_frames=clock.late,
            hud={"look-ahead": f"{snap.lookahead_s:g} s",
                 "source": f"{source.kind} {source.name}" if source is not None else "",
                 "scheduling p99": f"{clock.recent['p99_ms']:.2f} ms",
                 "tempo from": performer.tempo_source + (
                     f" ({performer.tempo_confidence:.0%} sure)"
                     if performer.tempo_confidence is not None else "")},
            params=gui_params(snap.config),
            presets=preset_names(snap.config),
            preset=snap.config["motion"]["preset"],
            message=snap.last_message,
            seq=self.seq,
        )
