"""What the window shows of a running daemon: ``ViewState`` snapshots built on
demand (pull, on the view's thread) from what the frame thread published and
the first performer's immutable plan, so drawing adds nothing to the frame clock."""
from __future__ import annotations

import bisect
from typing import Any

import numpy as np

from live.motion.keyframes import Kind
from live.motion.params import preset_names
from live.view.params import gui_params
from live.view.state import EMPTY_STATE, ViewState

TRAIL_S = 2.0          # the right hand's trail, seconds behind the render clock
TRAIL_POINTS = 60
PATH_POINTS = 90


class ViewFeed:
    def __init__(self, daemon: Any) -> None:
        self.daemon = daemon
        self.seq = 0

    def state(self) -> ViewState:
        daemon = self.daemon
        latest = daemon.latest
        if "pose" not in latest or not daemon.stations:
            return EMPTY_STATE
        performer = daemon.stations[0].performer
        render = latest["render_s"]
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
        clock = daemon.clock.stats
        self.seq += 1
        return ViewState(
            rig=performer.rig, pose=latest["pose"], time_s=render,
            trail=trail, path=path, boundaries=boundaries,
            last_beat_s=beats[-1] if beats else None,
            tempo_bpm=performer.tracker.tempo_bpm,
            segment=plan.plans[k].index if k >= 0 else None,
            late_frames=clock.late,
            hud={"look-ahead": f"{daemon.options.lookahead_s:g} s",
                 "source": f"{daemon.source.info.kind} {daemon.source.info.name}",
                 "scheduling p99": f"{clock.recent()['p99_ms']:.2f} ms"},
            params=gui_params(daemon.config),
            presets=preset_names(daemon.config),
            preset=daemon.config.get("motion", {}).get("preset"),
            message=daemon.last_message,
            seq=self.seq,
        )
