"""What a run did: the counters, the status line and the ``--stats-json`` document,
the last two read from ``DaemonSnapshot`` records (live.runtime.snapshot)."""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from live.runtime.snapshot import DaemonSnapshot, PerformerSnapshot

# the per-performer keys of the stats document that hold a sink's counters
# (None when the performer has no sink of that name)
SINK_KEYS = ("vmc", "osc")


@dataclass(slots=True)
class RunStats:
    """The daemon's own counters (the worker and the guards count here)."""

    started: float = field(default_factory=time.perf_counter)
    messages: int = 0
    segments: int = 0
    changes: int = 0
    refused: int = 0
    reloads: int = 0
    thread_failures: int = 0
    queue_max: int = 0          # most input messages waiting at once for the worker
    summary: dict = field(default_factory=dict)


def status_line(now: DaemonSnapshot, before: DaemonSnapshot | None = None) -> str:
    """One line of rates since ``before`` (None: since the start) and totals."""
    then_s, notes, frames = ((before.time_s, before.notes, before.clock.frames) if before is not None
                             else (now.started_s, 0, 0))
    dt = max(1e-6, now.time_s - then_s)
    notes_rate = (now.notes - notes) / dt
    fps = (now.clock.frames - frames) / dt
    clock = now.clock
    return (f"live-motion: {notes_rate:5.1f} notes/s  {now.segments} segments  {fps:5.1f} fps  "
            f"{clock.late} late  worst {clock.worst_error_s * 1e3:.1f} ms"
            + "".join(f"  {tempo_text(p)}" for p in now.performers))


def tempo_text(p: PerformerSnapshot) -> str:
    """A performer's tempo and where it comes from, for the status line and the HUD."""
    if p.tempo_confidence is not None and p.tempo_source == "estimate":
        return f"{p.tempo_bpm:.1f} bpm (heard, {p.tempo_confidence:.0%})"
    return f"{p.tempo_bpm:.1f} bpm ({p.tempo_source})"


def report(snap: DaemonSnapshot) -> dict[str, Any]:
    performers = []
    for p in snap.performers:
        entry = {
            "name": p.name,
            "melody_channel": p.melody_channel,
            "rhythm_channel": p.rhythm_channel,
            "rig": p.rig.name,
            "notes": p.notes,
            "segments": p.segments,
            "tracker": asdict(p.tracker),
            "segmenter": asdict(p.segmenter),
            "tempo_bpm": round(p.tempo_bpm, 3),
            "tempo_source": p.tempo_source,
            "tempo_confidence": p.tempo_confidence,
            # the estimate as it changed: [seconds since the run started, bpm, confidence]
            "tempo_history": [[round(t - snap.started_s, 3), round(bpm, 2), conf]
                              for t, bpm, conf in p.tempo_history],
            # where another part led while the melody rested, in seconds since the run started
            "followed": [dataclasses.replace(f, start_s=f.start_s - snap.started_s,
                                             end_s=f.end_s - snap.started_s).as_json()
                         for f in p.followed],
            # plans the worker finished after their start was drawn, eased in (runtime/handover.py)
            "late_plans": {"handovers": p.handovers, "widest_gap_cm": round(p.handover_gap_m * 100, 2)},
        }
        for key in SINK_KEYS:
            stats = p.sink(key)
            entry[key] = asdict(stats) if stats is not None else None
        performers.append(entry)
    clock = snap.clock
    source = snap.source
    return {
        "elapsed_s": round(snap.time_s - snap.started_s, 3),
        "fps_target": snap.fps_target,
        "lookahead_s": snap.lookahead_s,
        "frames": clock.frames,
        "late_frames": clock.late,
        "skipped_frames": clock.skipped,
        "scheduling_error_ms": dict(clock.recent),
        "worst_scheduling_error_ms": round(clock.worst_error_s * 1e3, 3),
        "frame_thread_priority": clock.priority,        # realtime (SCHED_FIFO); 0: ordinary
        "messages": snap.messages,
        "input_callback_failures": snap.input_callback_failures,
        "input_queue_max": snap.input_queue_max,
        "segments": sum(p["segments"] for p in performers),
        "changes": snap.changes,
        "refused_changes": snap.refused_changes,
        "config_reloads": snap.config_reloads,
        "thread_failures": snap.thread_failures,
        "source": asdict(source) if source is not None else None,
        "thru": asdict(snap.thru) if snap.thru is not None else None,
        "control": ({"accepted": snap.control.accepted, "warnings": dict(snap.control.warnings)}
                    if snap.control is not None else None),
        "performers": performers,
    }


def write_stats(path: str | Path, doc: dict[str, Any]) -> None:
    Path(path).write_text(json.dumps(doc, indent=1, default=str) + "\n", encoding="utf-8")
