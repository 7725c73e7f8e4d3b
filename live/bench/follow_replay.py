"""A file replayed into the daemon's performer on a simulated clock, and what a
viewer of its output would measure (``live-motion bench follow``, tests/test_follow.py).

The performer is built as ``run`` builds it (``build_performers``); messages are
fed at their file times and ``advance`` is called every ``tick_s``, as the
daemon's worker does; a frame is sampled every 1/fps at the render clock, as
the frame thread does, and the poses are solved and measured afterwards.
"""
from __future__ import annotations

import copy
import time
from collections.abc import Mapping
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np

from live.body.ik import BodyTargets, solve_pose
from live.body.rig import Rig, forward_kinematics
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.midi.song import load_song
from live.motion.keyframes import Kind
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.reactive import ReactivePerformer
from live.segmentation.dp import make_segment, segment_notes, total_cost
from live.segmentation.objective import SegmentParams

START_S = 100.0          # the simulated clock's reading at the file's start
STOP_SPEED = 0.02        # m/s: a 60 fps frame step under this (or a tenth of the approach) is a stop
REVERSAL_M = 0.005       # x travel against the sweep beyond this inside a sweep is a reversal


@dataclass(frozen=True, slots=True)
class Keyframe:
    onset_s: float        # file time of the note
    shown_s: float        # file time the hand meets it (render clock)
    point: np.ndarray
    pitch: int
    is_beat: bool
    sweep: int


@dataclass(frozen=True, slots=True)
class FollowRun:
    lookahead_s: float
    mode: str                      # "live" or "score"
    fps: float
    times: np.ndarray              # frame render times (file time)
    wrist: np.ndarray              # (n, 3) FK right wrist
    left: np.ndarray               # (n, 3) FK left wrist
    positions: np.ndarray          # (n, joints, 3) FK of every joint
    rotations: np.ndarray          # their world rotations
    rig: Rig
    keyframes: tuple[Keyframe, ...]
    boundaries: tuple[int, ...]    # note index opening each sweep
    cue_latency_s: np.ndarray      # per note cue: wall time out - wall time played
    offline_wrist: np.ndarray      # (n, 3) FK right wrist of the offline render at ``times``
    offline_segments: int
    offline_cost: float
    sweep_cost: float
    duration_s: float
    cpu_s: float


def replay(path: str, lookahead_s: float, config: Mapping[str, Any], *, fps: float = 60.0,
           tick_s: float = 0.002, follow: str | None = None, rig: str = "adult",
           tempo: str | float | None = None) -> FollowRun:
    """``tempo``: None, the file's tempo map sent as MIDI clock (a sequencer);
    else played as from a keyboard, no clock, with the performer told that
    tempo (``--bpm``) or, "auto", left to hear it (``--tempo auto``)."""
    settings: dict[str, Any] = copy.deepcopy(dict(config))
    if follow is not None:
        settings["live"] = {**settings["live"], "follow": follow}
    config = settings
    data = read_midi(path)
    setup = PerformerSetup(rig=rig, vmc=None)
    bpm = tempo if isinstance(tempo, (int, float)) else None
    perf = build_performers(config, setup, data, lookahead_s, bpm, tempo_auto=tempo == "auto")[0]
    messages = list(schedule(data, clock=tempo is None))
    end = messages[-1][0] if messages else 0.0
    cues: dict[float, float] = {}
    seen_plans: dict[int, Any] = {}
    targets: list[BodyTargets] = []
    frame_times: list[float] = []
    i, t, next_frame, finished = 0, 0.0, 0.0, False
    cpu0 = time.process_time()
    while t <= end + lookahead_s + 3.0:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(START_S + messages[i][0], messages[i][1])
            i += 1
        if i >= len(messages) and t > end + 0.05 and not finished:
            perf.finish(START_S + t)   # as the daemon does once its source is done
            finished = True
        else:
            perf.advance(START_S + t)
        for event in perf.take_events():
            if event.kind == "note":
                cues.setdefault(event.t, max(event.t + lookahead_s, START_S + t))
        for sp in perf.plan.plans:
            seen_plans.setdefault(sp.index, sp)
        while next_frame <= t:
            render = START_S + next_frame - lookahead_s
            frame_times.append(render - START_S)
            targets.append(perf.plan.sample(render))
            next_frame += 1.0 / fps
        t += tick_s
    cpu = time.process_time() - cpu0
    stacked = BodyTargets(*(np.stack([getattr(b, f) for b in targets])
                            for f in BodyTargets.__dataclass_fields__))
    pose = solve_pose(perf.rig, stacked)
    fk = forward_kinematics(perf.rig, pose)
    wrist = fk.positions[:, perf.rig.index("r_wrist")]
    song = load_song(path, config=config)
    if isinstance(perf, ReactivePerformer):
        keys = tuple(Keyframe(o - START_S, s - START_S, np.asarray(p), pitch, beat, k)
                     for o, s, p, pitch, beat, k in perf.keyframes)
    else:
        keys = tuple(Keyframe(float(tk) - START_S, float(tk) - START_S, np.asarray(pt),
                              int(note.pitch), bool(kind == Kind.BEAT), sp.index)
                     for sp in sorted(seen_plans.values(), key=lambda p: p.index)
                     for k, (tk, pt, kind) in enumerate(zip(sp.keyframes.times, sp.keyframes.points,
                                                            sp.keyframes.kinds, strict=True))
                     if (note := song.notes[sp.note_start + k]).pitch is not None)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    offline = segment_notes(song.notes, params)
    offline_fk = forward_kinematics(perf.rig, solve_pose(perf.rig, plan_song(
        offline, perf.rig, MotionParams.from_config(config)).sample_many(np.array(frame_times))))
    if isinstance(perf, ReactivePerformer):
        onsets = np.array([n.onset_s for n in song.notes])
        firsts: dict[int, float] = {}
        for key in keys:
            firsts.setdefault(key.sweep, key.onset_s)
        bounds = tuple(int(np.searchsorted(onsets, o - 1e-6)) for o in sorted(firsts.values()))
    else:
        bounds = tuple(sp.note_start for sp in sorted(seen_plans.values(), key=lambda p: p.index))
    latency = np.array([out - onset for onset, out in sorted(cues.items())])
    return FollowRun(lookahead_s, "live" if isinstance(perf, ReactivePerformer) else "score", fps,
                     np.array(frame_times), wrist, fk.positions[:, perf.rig.index("l_wrist")],
                     fk.positions, fk.rotations, perf.rig,
                     keys, bounds, latency, offline_fk.positions[:, perf.rig.index("r_wrist")],
                     len(offline), total_cost(offline),
                     _sweep_cost(song.notes, bounds, params), song.duration_s, cpu)


def with_offline_rho_ref(config: Mapping[str, Any], path: str) -> dict[str, Any]:
    """``config`` with ``segment.rho_ref`` pinned to what the offline render
    of ``path`` takes (live takes a running estimate): a replay then differs
    from offline by what is under test alone."""
    pinned: dict[str, Any] = copy.deepcopy(dict(config))
    notes = load_song(path, config=config).notes
    pinned["segment"]["rho_ref"] = SegmentParams.from_config(config).for_notes(notes).rho_ref
    return pinned


def _sweep_cost(notes: tuple[Any, ...], starts: tuple[int, ...], params: SegmentParams) -> float:
    """The DP objective of the segmentation the sweeps played: a boundary before
    each note that opened a sweep."""
    bounds = sorted({0, len(notes), *starts})
    return sum(make_segment(notes, a, b, params).cost for a, b in pairwise(bounds) if b > a)


def measure(run: FollowRun) -> dict[str, float]:
    """The figures of quality against latency (docs/DESIGN.md §3.4), from what the output showed."""
    keys = run.keyframes
    sweeps: dict[int, list[Keyframe]] = {}
    for k in keys:
        sweeps.setdefault(k.sweep, []).append(k)
    groups = [g for _, g in sorted(sweeps.items())]
    minutes = run.duration_s / 60.0
    travel = [np.sign(g[-1].point[0] - g[0].point[0]) for g in groups if len(g) > 1]
    alternation = float(np.mean([a != b for a, b in pairwise(travel)])) if len(travel) > 1 else 1.0
    ordered = [_keeps_order(g) for g in groups if len(g) > 1]
    step = np.linalg.norm(np.diff(run.wrist, axis=0), axis=1)
    return {
        "lookahead_s": run.lookahead_s,
        "segments_per_min": len(groups) / minutes,
        "offline_segments_per_min": run.offline_segments / minutes,
        "segment_ratio": len(groups) / max(1, run.offline_segments),
        "cost_gap": run.sweep_cost / run.offline_cost - 1.0 if run.offline_cost else 0.0,
        "offline_rms_m": _offline_rms(run),
        "alternation": alternation,
        "pitch_order": float(np.mean(ordered)) if ordered else 1.0,
        "beat_stops_seen": _stops_seen(run),
        "max_step_m": float(step.max()) if len(step) else 0.0,
        "reversals": _reversals(run, groups),
        "cue_latency_median_s": float(np.median(run.cue_latency_s)) if len(run.cue_latency_s) else 0.0,
        "cue_latency_max_s": float(np.max(run.cue_latency_s)) if len(run.cue_latency_s) else 0.0,
        "keyframe_latency_max_s": max((k.shown_s - k.onset_s for k in keys), default=0.0)
        + run.lookahead_s,
        "cpu_share": run.cpu_s / max(run.duration_s, 1e-9),
    }


def _offline_rms(run: FollowRun) -> float:
    """The right wrist's RMS distance from the offline render's while the piece plays."""
    playing = (run.times >= 0.0) & (run.times <= run.duration_s)
    gap = run.wrist[playing] - run.offline_wrist[playing]
    return float(np.sqrt(np.mean(np.sum(gap ** 2, axis=1)))) if len(gap) else 0.0


def _keeps_order(group: list[Keyframe]) -> bool:
    p = np.array([k.pitch for k in group])
    y = np.array([k.point[1] for k in group])
    higher = p[:, None] > p[None, :]
    return bool(np.all((y[:, None] - y[None, :])[higher] > 1e-4))


def _stops_seen(run: FollowRun) -> float:
    """Share of beats where some 60 fps frame step near the beat moves the wrist
    under a tenth of the approach's (or STOP_SPEED): the stop a viewer sees."""
    beats = [k.shown_s for k in run.keyframes if k.is_beat]
    if not beats:
        return 1.0
    t, w = run.times, run.wrist
    v = np.linalg.norm(np.diff(w, axis=0), axis=1) * run.fps
    seen = []
    for tb in beats:
        j = int(np.searchsorted(t, tb))
        if j < 3 or j + 4 >= len(t):
            continue
        seen.append(v[j - 1:j + 2].min() < max(STOP_SPEED, 0.1 * v[j - 3:j - 1].max()))
    return float(np.mean(seen)) if seen else 1.0


def _reversals(run: FollowRun, groups: list[list[Keyframe]]) -> int:
    """Sweeps inside which the wrist travels back against the sweep by more than REVERSAL_M."""
    count = 0
    for g in groups:
        if len(g) < 2:
            continue
        direction = np.sign(g[-1].point[0] - g[0].point[0])
        lo, hi = g[0].shown_s, g[-1].shown_s     # its notes (a silence after may take the hand home)
        mask = (run.times >= lo) & (run.times <= hi)
        x = run.wrist[mask, 0] * direction
        if len(x) > 1 and float(np.max(np.maximum.accumulate(x) - x)) > REVERSAL_M:
            count += 1
    return count
