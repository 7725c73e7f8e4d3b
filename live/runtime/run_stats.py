"""What a run did: the counters, the status line and the ``--stats-json`` document."""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any


@dataclass(slots=True)
class RunStats:
    started: float = field(default_factory=time.perf_counter)
    messages: int = 0
    segments: int = 0
    changes: int = 0
    refused: int = 0
    reloads: int = 0
    thread_failures: int = 0
    queue_max: int = 0          # most input messages waiting at once for the worker
    summary: dict = field(default_factory=dict)
    _last_messages: int = 0
    _last_frames: int = 0
    _last_time: float = field(default_factory=time.perf_counter)

    def finish(self, daemon: Any) -> None:
        self.summary = report(daemon)


def _rates(daemon: Any) -> tuple[float, float]:
    stats = daemon.stats
    now = time.perf_counter()
    dt = max(1e-6, now - stats._last_time)
    notes = sum(s.performer.notes_seen for s in daemon.stations)
    frames = daemon.clock.stats.frames
    notes_rate = (notes - stats._last_messages) / dt
    fps = (frames - stats._last_frames) / dt
    stats._last_messages, stats._last_frames, stats._last_time = notes, frames, now
    return notes_rate, fps


def status_line(daemon: Any) -> str:
    notes_rate, fps = _rates(daemon)
    clock = daemon.clock.stats
    segments = sum(s.performer.segments_planned for s in daemon.stations)
    return (f"live-motion: {notes_rate:5.1f} notes/s  {segments} segments  {fps:5.1f} fps  "
            f"{clock.late} late  worst {clock.worst_error_s * 1e3:.1f} ms")


def report(daemon: Any) -> dict[str, Any]:
    clock = daemon.clock.stats
    elapsed = time.perf_counter() - daemon.stats.started
    performers = []
    for s in daemon.stations:
        p = s.performer
        performers.append({
            "name": p.spec.name,
            "melody_channel": p.spec.melody + 1 if p.spec.melody is not None else None,
            "rhythm_channel": p.spec.rhythm + 1 if p.spec.rhythm is not None else "clock",
            "rig": p.rig.name,
            "notes": p.notes_seen,
            "segments": p.segments_planned,
            "tracker": asdict(p.tracker.stats),
            "segmenter": asdict(p.segmenter.stats),
            "tempo_bpm": round(p.tracker.tempo_bpm, 3),
            "vmc": asdict(s.vmc.stats()) if s.vmc is not None else None,
            "osc": asdict(s.osc.stats()) if s.osc is not None else None,
        })
    source = daemon.source
    doc = {
        "elapsed_s": round(elapsed, 3),
        "fps_target": daemon.options.fps,
        "lookahead_s": daemon.options.lookahead_s,
        "frames": clock.frames,
        "late_frames": clock.late,
        "skipped_frames": clock.skipped,
        "scheduling_error_ms": clock.recent(),
        "worst_scheduling_error_ms": round(clock.worst_error_s * 1e3, 3),
        "messages": daemon.stats.messages,
        "input_callback_failures": daemon.queue.failures,
        "input_queue_max": daemon.stats.queue_max,
        "segments": sum(p["segments"] for p in performers),
        "changes": daemon.stats.changes,
        "refused_changes": daemon.stats.refused,
        "config_reloads": daemon.stats.reloads,
        "thread_failures": daemon.stats.thread_failures,
        "source": {"kind": source.info.kind, "name": source.info.name,
                   "losses": getattr(source, "losses", 0),
                   "reconnects": getattr(source, "reconnects", 0)} if source else None,
        "thru": asdict(daemon.thru.stats()) if daemon.thru is not None else None,
        "control": ({"accepted": daemon.control.accepted,
                     "warnings": dict(daemon.control.warnings.counts)}
                    if daemon.control is not None else None),
        "performers": performers,
    }
    return doc


def write_stats(path: str | Path, doc: dict[str, Any]) -> None:
    Path(path).write_text(json.dumps(doc, indent=1, default=str) + "\n", encoding="utf-8")
