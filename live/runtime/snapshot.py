"""What a running daemon looks like at one instant, as immutable records.

``Daemon.snapshot()`` builds one on demand, from any thread; the status line,
the ``--stats-json`` document (``live.runtime.run_stats``) and the window
(``live.view.feed``) read these, never the daemon's own attributes. Counters
are copied, plans and rigs are immutable already, and the configuration is the
mapping the daemon replaces whole on every change.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from live.body.rig import Rig
from live.midi.lead import Followed
from live.midi.notes import TrackerStats
from live.motion.motion_plan import MotionPlan
from live.output.sink import SinkStats, ThruStats
from live.segmentation.online import OnlineStats


@dataclass(frozen=True, slots=True)
class ClockSnapshot:
    frames: int
    late: int
    skipped: int
    worst_error_s: float
    recent: Mapping[str, float]       # median_ms, p99_ms, max_ms of recent wake errors
    priority: int = 0                 # the frame thread's realtime priority (0: ordinary scheduling)


@dataclass(frozen=True, slots=True)
class SourceSnapshot:
    kind: str
    name: str
    losses: int
    reconnects: int


@dataclass(frozen=True, slots=True)
class ControlSnapshot:
    accepted: int
    warnings: Mapping[str, int]


@dataclass(frozen=True, slots=True)
class PerformerSnapshot:
    name: str
    melody_channel: int | None        # 1-16; None: every channel
    rhythm_channel: int | str         # 1-16 or "clock"
    rig: Rig
    notes: int
    segments: int
    tracker: TrackerStats
    segmenter: OnlineStats
    tempo_bpm: float
    plan: MotionPlan
    sinks: tuple[SinkStats, ...]
    followed: tuple[Followed, ...] = ()   # where another part led (input times)
    handovers: int = 0                    # new plans taken over by the frame thread (live follow)
    handover_gap_m: float = 0.0           # the widest wrist gap one was eased in with
    tempo_source: str = "default"        # fixed, meta, clock, estimate, default (NoteTracker.tempo_source)
    tempo_confidence: float | None = None   # the estimate's (live/midi/tempo.py), if estimated
    tempo_history: tuple[tuple[float, float, float], ...] = ()   # (input time, bpm, confidence)

    def sink(self, name: str) -> SinkStats | None:
        """The counters of this performer's sink called ``name``, if it has one."""
        return next((s for s in self.sinks if s.name == name), None)


@dataclass(frozen=True, slots=True)
class DaemonSnapshot:
    time_s: float                     # perf_counter when taken
    started_s: float                  # perf_counter when the run started
    fps_target: float
    lookahead_s: float
    clock: ClockSnapshot
    messages: int
    input_callback_failures: int
    input_queue_max: int
    changes: int
    refused_changes: int
    config_reloads: int
    thread_failures: int
    source: SourceSnapshot | None
    thru: ThruStats | None
    control: ControlSnapshot | None
    performers: tuple[PerformerSnapshot, ...]
    config: Mapping[str, Any]
    last_message: str                 # the answer to the last control (for the view)

    @property
    def notes(self) -> int:
        return sum(p.notes for p in self.performers)

    @property
    def segments(self) -> int:
        return sum(p.segments for p in self.performers)
