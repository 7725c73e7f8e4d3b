"""Draw time per frame of the avatar view at 1280x720 on this machine's
renderer (headless EGL; Mesa llvmpipe here): a moving pose with its trail,
path, boundaries, beat flashes and the HUD, timed to glFinish, so the time
includes the (software) GPU's work. Goal: median <= 8 ms, so 60 fps holds.
With ``--rig`` a VRM avatar every case is timed twice: the avatar drawn
skinned, and the capsule figure in its place.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from live.bench.stats import summary, table, write_json
from live.body.rig import DEFAULT_RIG
from live.commands import checks
from live.commands.checks import Bounded, RigArg, Size

GOAL_MS = 8.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frames", type=Bounded(1, 100_000, integer=True), default=300,
                        help="frames timed per case (default: %(default)s)")
    parser.add_argument("--warmup", type=Bounded(0, 100_000, integer=True), default=20,
                        help="untimed frames first (default: %(default)s)")
    parser.add_argument("--size", type=Size("view.width", "view.height"), default="1280x720",
                        help="WxH (default: %(default)s)")
    parser.add_argument("--rig", type=RigArg(), default=DEFAULT_RIG,
                        help="rig name or file (default: %(default)s)")


def run(args: argparse.Namespace) -> int:
    from live.body.rigs import load_rig
    rig = load_rig(args.rig)
    checks.start_work()
    from live.view.display import prepare, require
    prepare(headless=True)
    require(headless=True)
    from pyglet import gl

    from live.view.clip import clip_states
    from live.view.demo import bar_times, beat_times, swing_poses
    from live.view.offscreen import Offscreen
    from live.view.state import Param

    width, height = args.size
    fps = 60.0
    n = args.frames + args.warmup
    duration = n / fps
    params = tuple(Param(f"w{i}", 1.0, 0.0, 100.0) for i in range(1, 5)) + (
        Param("L1", 0.25, 0.0, 2.0), Param("L2", 0.15, 0.0, 2.0), Param("bounce", 0.4, 0.0, 1.0),
        Param("x_scale", 0.8, 0.0, 2.0), Param("y_scale", 0.03, 0.0, 0.2))
    states = list(clip_states(rig, swing_poses(rig, np.arange(n) / fps), fps,
                              boundaries_s=bar_times(duration), beats_s=beat_times(duration),
                              tempo_bpm=96.0, params=params, hud={"latency": "0.50 s"}))
    # The window draws without multisampling on a software renderer (as here);
    # the offscreen video path multisamples, so both are measured.
    settings = [("window: no MSAA, HUD", 0, True), ("no MSAA, no HUD", 0, False),
                ("video: MSAA 4x, HUD", 4, True)]
    from live.view.avatar import avatar_model
    figures = ("avatar", "capsules") if avatar_model(rig) is not None else ("capsules",)
    cases = [(f"{name} [{figure}]" if len(figures) > 1 else name, samples, hud, figure)
             for name, samples, hud in settings for figure in figures]
    doc: dict = {"size": [width, height], "frames": args.frames, "goal_median_ms": GOAL_MS,
                 "renderer": "", "cpus": os.cpu_count(), "cases": []}
    load_before = os.getloadavg()[0]
    rows = []
    for name, samples, hud, figure in cases:
        with Offscreen(width, height, samples=samples, hud=hud) as off:
            off.scene.skinned = figure == "avatar"
            doc["renderer"] = gl.gl_info.get_renderer()
            off.hud_info.fps = 60.0
            draw, read = [], []
            for i, state in enumerate(states):
                t0 = time.perf_counter()
                off.draw(state)
                gl.glFinish()
                t1 = time.perf_counter()
                if i >= args.warmup:
                    draw.append((t1 - t0) * 1e3)
                    if i % 10 == 0:     # readback is the video path, not the window's
                        off.read()
                        read.append((time.perf_counter() - t1) * 1e3)
        d, r = summary(draw), summary(read)
        rows.append([name, off.samples, d["median"], d["p99"], d["max"], r["median"],
                     "yes" if d["median"] <= GOAL_MS else "NO"])
        doc["cases"].append({"name": name, "samples": off.samples, "hud": hud, "figure": figure,
                             "draw_ms": d, "readback_ms": r})
        print(f"  {name} done", file=sys.stderr)
    # llvmpipe draws on every core: other work on the machine shows up here
    doc["load_avg_1min"] = [load_before, os.getloadavg()[0]]
    print(f"View draw time per frame, {width}x{height}, {args.frames} frames ({doc['renderer']}, "
          f"{doc['cpus']} cores, load {load_before:.1f} -> {os.getloadavg()[0]:.1f}):")
    print(table(["case", "samples", "median ms", "p99 ms", "max ms", "readback ms",
                 f"<= {GOAL_MS:g} ms"], rows))
    write_json(args.out, doc)
    print(f"\nwrote {args.out}")
    return 0
