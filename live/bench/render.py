"""Render benchmark: offline speed for a piece of about five minutes at 60 fps
(the demo looped, or any file), the planner's cost per segment, and the
per-frame cost the live path pays for one avatar: the frame thread's work
(``MotionPlan.sample_rows``, ``solve_pose_rows``, the fingers and legs laid
on (``with_limbs``, as ``Performer.pose_at`` does), forward kinematics and the
VMC frame's bytes; each frame's wall and CPU time, and its own cost: its
fastest of a few). Goals (docs/MOTION.md, Speed): at least 2,000x real time
offline, a live frame's p99 at most 0.06 ms, ``plan_segment`` median at most 1 ms."""
from __future__ import annotations

import argparse
import gc
import math
import sys
import time
from dataclasses import replace

import numpy as np

from live.bench.stats import summary, table, write_json
from live.body.ik import solve_pose_rows
from live.body.rig import DEFAULT_RIG, forward_kinematics
from live.body.rigs import load_rig
from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Name, RigArg
from live.commands.render import FPS
from live.config.loader import load_config
from live.midi.notes import Note
from live.midi.song import load_song
from live.motion import planner
from live.motion.layers import with_limbs
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.output.vmc import VmcEncoder
from live.render.beat_alignment import beat_alignment
from live.render.bvh import bvh_text
from live.render.offline import frame_times, render_plan
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams

GOAL_REALTIME = 2000.0
GOAL_P99_MS = 0.06
GOAL_PLAN_SEGMENT_MS = 1.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--file", type=MidiFile(), default="demo",
                        help="the music to loop (default: demo)")
    parser.add_argument("--minutes", type=Bounded(0.01, 600.0), default=5.0,
                        help="length to loop it to")
    parser.add_argument("--fps", type=FPS, default=60.0)
    parser.add_argument("--rig", type=RigArg(), default=DEFAULT_RIG)
    parser.add_argument("--preset", type=Name("motion.preset"), default=None)
    parser.add_argument("--repeats", type=Bounded(1, 1000, integer=True), default=3)
    parser.add_argument("--frames", type=Bounded(1, 10_000_000, integer=True), default=5000,
                        help="live frames to time one by one (default: 5000)")


def looped(notes: tuple[Note, ...], duration_s: float) -> tuple[tuple[Note, ...], float]:
    """The notes repeated end to end until they last ``duration_s``."""
    span = max(n.end_s for n in notes) + 0.5
    out: list[Note] = []
    shift = 0.0
    while shift < duration_s:
        out.extend(replace(n, onset_s=n.onset_s + shift) for n in notes
                   if n.onset_s + shift < duration_s)
        shift += span
    return tuple(out), duration_s


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _frame(plan, rig, encoder: VmcEncoder, t: float) -> None:
    """The frame thread's work for one avatar at ``t`` (live/runtime/daemon.py)."""
    rows = plan.sample_rows(t)
    pose = with_limbs(rig, plan, t, solve_pose_rows(rig, rows), rows[3][0])
    forward_kinematics(rig, pose)
    encoder.encode(pose, t)


def _plan_segments(segments, rig, params, repeats: int) -> dict:
    """Wall ms of each ``plan_segment`` call while planning the song ``repeats`` times."""
    took = []
    plan_segment = planner.plan_segment

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return plan_segment(*args, **kwargs)
        finally:
            took.append((time.perf_counter() - t0) * 1e3)
    planner.plan_segment = timed
    try:
        for _ in range(max(1, repeats)):
            plan_song(segments, rig, params)
    finally:
        planner.plan_segment = plan_segment
    return summary(took)


def _live_round(plan, rig, times: np.ndarray) -> tuple[dict, dict, dict]:
    """Per-frame wall times of the sample and of the whole frame, and the
    frame's CPU time (this thread's: what the work costs without the time
    other processes on a shared machine take from it)."""
    sample_s, frame_s, cpu_s = [], [], []
    encoder = VmcEncoder(rig)
    gc_was = gc.isenabled()
    gc.disable()          # a collection pause is the daemon's GC policy, not this work
    clock, cpu_clock = time.perf_counter, time.thread_time
    try:
        for t in times:
            c0 = cpu_clock()
            t0 = clock()
            rows = plan.sample_rows(float(t))
            t1 = clock()
            pose = with_limbs(rig, plan, float(t), solve_pose_rows(rig, rows), rows[3][0])
            forward_kinematics(rig, pose)
            encoder.encode(pose, float(t))
            t2 = clock()
            c1 = cpu_clock()
            sample_s.append((t1 - t0) * 1e3)
            frame_s.append((t2 - t0) * 1e3)
            cpu_s.append((c1 - c0) * 1e3)
    finally:
        if gc_was:
            gc.enable()
    return summary(sample_s), summary(frame_s), summary(cpu_s)


FASTEST_OF = 3          # each frame solved this many times in a row for its own cost


def _own_cost(plan, rig, times: np.ndarray) -> dict:
    """Each frame's fastest of FASTEST_OF back-to-back solves (wall ms): what
    the frame's work costs, a burst of other processes dropping out unless it
    lasts through all of them. Its p99 against the round's tells how much of
    that p99 is the music's slow frames and how much the machine's load."""
    own = []
    encoder = VmcEncoder(rig)
    gc_was = gc.isenabled()
    gc.disable()
    clock = time.perf_counter
    try:
        for t in times:
            t = float(t)
            best = math.inf
            for _ in range(FASTEST_OF):
                t0 = clock()
                _frame(plan, rig, encoder, t)
                best = min(best, clock() - t0)
            own.append(best * 1e3)
    finally:
        if gc_was:
            gc.enable()
    return summary(own)


def run(args: argparse.Namespace) -> int:
    config = load_config()
    params = MotionParams.from_config(config, args.preset)
    rig = load_rig(args.rig)
    song = load_song(args.file, config=config)
    checks.start_work()
    notes, duration = looped(song.notes, args.minutes * 60.0)
    seg_params = SegmentParams.from_config(config).for_notes(notes)
    times = frame_times(duration, args.fps)
    frames = len(times)

    segments = segment_notes(notes, seg_params)
    t_segment = _best(lambda: segment_notes(notes, seg_params), args.repeats)
    t_plan = _best(lambda: plan_song(segments, rig, params), args.repeats)
    plan = plan_song(segments, rig, params)
    t_motion = _best(lambda: render_plan(plan, rig, times), args.repeats)
    rendered = render_plan(plan, rig, times)
    t_bvh = _best(lambda: bvh_text(rig, rendered.pose, args.fps), args.repeats)
    alignment = beat_alignment(rendered.positions, args.fps, [n.onset_s for n in notes if n.is_beat])
    total = t_segment + t_plan + t_motion + t_bvh
    motion_only = t_plan + t_motion

    # The live path: one frame at a time, as the daemon's clock asks for it.
    live_times = times[np.linspace(0, frames - 1, min(frames, args.frames)).astype(int)]
    encoder = VmcEncoder(rig)
    for t in live_times[:200]:                       # warm caches and code paths
        _frame(plan, rig, encoder, float(t))
    per_segment = _plan_segments(segments, rig, params, args.repeats)
    # Other work on a shared machine preempts single frames: time several
    # rounds and keep the quietest (the lowest p99), reporting every round's p99.
    rounds = [_live_round(plan, rig, live_times) for _ in range(max(1, args.repeats))]
    sample_ms, frame_ms, cpu_ms = min(rounds, key=lambda r: r[1]["p99"])
    all_p99 = [r[1]["p99"] for r in rounds]
    own_ms = _own_cost(plan, rig, live_times)

    def rate(seconds: float) -> tuple[float, float]:
        return frames / seconds, duration / seconds

    rows = []
    for name, secs in (("segment (DP)", t_segment), ("plan", t_plan),
                       ("sample + IK + FK", t_motion), ("BVH text", t_bvh),
                       ("motion (plan + sample + IK + FK)", motion_only),
                       ("whole render", total)):
        fps_, x_rt = rate(secs)
        rows.append([name, secs * 1e3, fps_, x_rt])
    print(f"offline: {song.path} looped to {duration:.0f} s, {len(notes)} notes, "
          f"{len(segments)} segments, {frames} frames at {args.fps:g} fps, rig {rig.name}")
    print(table(["stage", "ms", "frames/s", "x real time"], rows))
    print()
    print(f"live, one frame at a time ({len(live_times)} frames, quietest of "
          f"{len(rounds)} rounds; p99 per round: {', '.join(f'{p:.3f}' for p in all_p99)} ms):")
    print(table(["cost", "median ms", "p99 ms", "max ms"],
                [["MotionPlan.sample_rows", sample_ms["median"], sample_ms["p99"], sample_ms["max"]],
                 ["sample + IK + layers + FK + VMC bytes", frame_ms["median"], frame_ms["p99"],
                  frame_ms["max"]],
                 ["the same, CPU time", cpu_ms["median"], cpu_ms["p99"], cpu_ms["max"]],
                 [f"the same, each frame's fastest of {FASTEST_OF}", own_ms["median"],
                  own_ms["p99"], own_ms["max"]]]))
    print(f"\nplan_segment, {per_segment['n']} calls: median {per_segment['median']:.3f} ms, "
          f"p99 {per_segment['p99']:.3f} ms")
    x_total = duration / total
    score = "-" if alignment.score is None else f"{alignment.score:.3f}"
    print(f"\nbeat alignment (Bailando's BAS over {alignment.music_beats} beats): {score}")
    ok_offline = x_total >= GOAL_REALTIME
    ok_live = frame_ms["p99"] <= GOAL_P99_MS
    ok_plan = per_segment["median"] <= GOAL_PLAN_SEGMENT_MS
    print(f"\ngoals: offline >= {GOAL_REALTIME:.0f}x real time: {x_total:,.0f}x "
          f"({'met' if ok_offline else 'MISSED'}); per-frame p99 <= {GOAL_P99_MS} ms: "
          f"{frame_ms['p99']:.3f} ms ({'met' if ok_live else 'MISSED'}); plan_segment median "
          f"<= {GOAL_PLAN_SEGMENT_MS} ms: {per_segment['median']:.3f} ms "
          f"({'met' if ok_plan else 'MISSED'})")
    write_json(args.out, {
        "benchmark": "render",
        "file": song.path, "duration_s": duration, "fps": args.fps, "frames": frames,
        "notes": len(notes), "segments": len(segments), "rig": rig.name,
        "preset": params.preset,
        "offline_s": {"segment": t_segment, "plan": t_plan, "sample_ik_fk": t_motion,
                      "bvh_text": t_bvh, "total": total},
        "offline_frames_per_s": frames / total,
        "offline_x_realtime": x_total,
        "motion_x_realtime": duration / motion_only,
        "live_sample_ms": sample_ms,
        "live_frame_ms": frame_ms,
        "live_frame_cpu_ms": cpu_ms,
        "live_frame_p99_ms_rounds": all_p99,
        "live_frame_own_ms": own_ms,
        "plan_segment_ms": per_segment,
        "beat_alignment": alignment.as_json(),
        "goals": {"x_realtime": GOAL_REALTIME, "p99_ms": GOAL_P99_MS,
                  "plan_segment_median_ms": GOAL_PLAN_SEGMENT_MS,
                  "offline_met": ok_offline, "live_met": ok_live, "plan_met": ok_plan},
    })
    print(f"wrote {args.out}", file=sys.stderr)
    return 0
