"""Batch benchmark: files and music-hours per second of ``live-motion batch``
with --jobs 1 and --jobs 2, alternating in one run (each the median of its
rounds), on the project's MIDI data and on a synthetic corpus of 1,000 files
made on the fly (varied lengths, one in 20 broken); and what the Lakh MIDI
Dataset (176,581 files) would take on 1, 64 and 1,000 cores at those rates.
Goal: --jobs 2 at least 1.7x the files per second of --jobs 1.

The machine may be shared, so beside each batch round runs a baseline round
with as many processes: a pure-Python loop of fixed work in each, which
needs nothing but the cores. Its jobs 2 / jobs 1 is what the machine gave two
processes during the run, and the batch's own ratio over it is the figure
that does not depend on the load (1.0: the batch scales as the bare loop)."""
from __future__ import annotations

import argparse
import multiprocessing
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from live.bench.stats import table, write_json
from live.commands import checks
from live.commands.checks import Bounded, CorpusInput
from live.commands.render import FPS
from live.corpus import FORMATS, Settings, discover, run_batch, runner_for
from live.corpus.synthetic import write_corpus

GOAL_SPEEDUP = 1.7
LOOP_STEPS = 20_000_000      # the baseline's work per process: about a second, quiet
LAKH_FILES = 176_581
CORES = (1, 64, 1000)
_REPO_DATA = Path(__file__).resolve().parent.parent.parent / "tests" / "data" / "midi"
DEFAULT_DATA = _REPO_DATA if _REPO_DATA.is_dir() else Path(__file__).resolve().parent.parent / "data"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", type=CorpusInput(), default=str(DEFAULT_DATA),
                        help="the project's corpus (default: %(default)s)")
    parser.add_argument("--files", type=Bounded(0, 1_000_000, integer=True), default=1000,
                        help="files in the synthetic corpus (default: 1000; 0: none)")
    parser.add_argument("--rounds", type=Bounded(1, 100, integer=True), default=3,
                        help="rounds of --jobs 1 and 2 on the project's data (default: 3)")
    parser.add_argument("--synthetic-rounds", type=Bounded(1, 100, integer=True), default=1,
                        help="rounds on the synthetic corpus (default: 1)")
    parser.add_argument("--fps", type=FPS, default=60.0)
    parser.add_argument("--loop-steps", type=Bounded(1000, 10**10, integer=True),
                        default=LOOP_STEPS, help="the baseline loop's steps per process "
                                                 "(default: %(default)s)")


def _one(sources: list, jobs: int, fps: float) -> dict[str, Any]:
    out = Path(tempfile.mkdtemp(prefix="live-motion-bench-batch-"))
    load_before = os.getloadavg()[0]
    try:
        summary = run_batch(sources, out, tuple(FORMATS), Settings(fps=fps), runner_for(jobs))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    files = summary.ok + summary.failed
    return {"jobs": jobs, "files": files, "ok": summary.ok, "failed": summary.failed,
            "seconds": summary.seconds, "music_s": summary.music_s,
            "files_per_s": files / summary.seconds,
            "music_h_per_s": summary.music_s / 3600.0 / summary.seconds,
            "load_before": load_before, "load_after": os.getloadavg()[0]}


def loop(steps: int) -> int:
    """The baseline's work: a pure-Python loop, no memory to speak of."""
    total = 0
    for i in range(steps):
        total += i & 7
    return total


def loop_rate(processes: int, steps: int = LOOP_STEPS) -> float:
    """Loop steps per second over ``processes`` processes at once (forked)."""
    with multiprocessing.get_context("fork").Pool(processes) as pool:
        pool.map(loop, [1000] * processes)          # the processes are up
        started = time.perf_counter()
        pool.map(loop, [steps] * processes, chunksize=1)
        return processes * steps / (time.perf_counter() - started)


def measure(name: str, sources: list, rounds: int, fps: float,
            steps: int = LOOP_STEPS) -> dict[str, Any]:
    """Rounds of --jobs 1 and --jobs 2, the order flipped every round, each
    beside a baseline round of the loop in as many processes."""
    runs: list[dict[str, Any]] = []
    for k in range(rounds):
        for jobs in ((1, 2) if k % 2 == 0 else (2, 1)):
            baseline = loop_rate(jobs, steps)
            runs.append({**_one(sources, jobs, fps), "loop_per_s": baseline})
            r = runs[-1]
            print(f"  {name} round {k + 1} --jobs {jobs}: {r['files_per_s']:.2f} files/s, "
                  f"{r['music_h_per_s'] * 3600:.0f} s of music/s, loop {baseline / 1e6:.1f} M/s "
                  f"(load {r['load_before']:.2f})", file=sys.stderr, flush=True)
    median = {jobs: {key: statistics.median(r[key] for r in runs if r["jobs"] == jobs)
                     for key in ("files_per_s", "music_h_per_s", "seconds", "loop_per_s")}
              for jobs in (1, 2)}
    first = runs[0]
    speedup = median[2]["files_per_s"] / median[1]["files_per_s"]
    loop_speedup = median[2]["loop_per_s"] / median[1]["loop_per_s"]
    return {"corpus": name, "files": first["files"], "ok": first["ok"], "failed": first["failed"],
            "music_h": first["music_s"] / 3600.0, "runs": runs,
            "median": {str(j): m for j, m in median.items()},
            "speedup": speedup, "loop_speedup": loop_speedup,
            "relative": speedup / loop_speedup}


def lakh(result: dict[str, Any]) -> dict[str, float]:
    """Hours for the Lakh MIDI Dataset at this corpus's per-file rate: one core
    at the --jobs 1 rate, more at the --jobs 2 rate per two cores (the
    scaling measured here, assumed to hold), files of this corpus's mean length."""
    per_core = result["median"]["2"]["files_per_s"] / 2.0
    hours = {"1": LAKH_FILES / result["median"]["1"]["files_per_s"] / 3600.0}
    for cores in CORES[1:]:
        hours[str(cores)] = LAKH_FILES / (per_core * cores) / 3600.0
    return hours


def run(args: argparse.Namespace) -> int:
    data_sources = discover([args.data])
    checks.start_work()
    results = [measure("project data", data_sources, args.rounds, args.fps, args.loop_steps)]
    if args.files:
        with tempfile.TemporaryDirectory(prefix="live-motion-synthetic-") as tmp:
            write_corpus(tmp, args.files)
            results.append(measure(f"synthetic {args.files}", discover([tmp]),
                                   args.synthetic_rounds, args.fps, args.loop_steps))
    rows = []
    for r in results:
        m1, m2 = r["median"]["1"], r["median"]["2"]
        rows.append([r["corpus"], r["files"], r["failed"], r["music_h"], m1["files_per_s"],
                     m2["files_per_s"], r["speedup"], r["loop_speedup"], r["relative"],
                     m1["music_h_per_s"] * 3600, m2["music_h_per_s"] * 3600])
    print(f"batch at {args.fps:g} fps, formats {','.join(FORMATS)}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.2f} at the end")
    print(table(["corpus", "files", "failed", "music h", "files/s j1", "files/s j2", "j2/j1",
                 "loop j2/j1", "j2/j1 over loop's", "music s/s j1", "music s/s j2"], rows))
    print(f"\nLakh MIDI Dataset ({LAKH_FILES:,} files), hours, at these per-file rates:")
    print(table(["corpus"] + [f"{c} cores" for c in CORES],
                [[r["corpus"], *lakh(r).values()] for r in results]))
    ok = all(r["speedup"] >= GOAL_SPEEDUP for r in results)
    print(f"\ngoal: --jobs 2 >= {GOAL_SPEEDUP}x --jobs 1: "
          + ", ".join(f"{r['corpus']} {r['speedup']:.2f}x" for r in results)
          + f" ({'met' if ok else 'MISSED'}); the bare loop in the same run: "
          + ", ".join(f"{r['loop_speedup']:.2f}x" for r in results))
    write_json(args.out, {"benchmark": "batch", "fps": args.fps, "formats": list(FORMATS),
                          "cpu_count": os.cpu_count(), "results": results,
                          "lakh_hours": {r["corpus"]: lakh(r) for r in results},
                          "goal": {"speedup": GOAL_SPEEDUP, "met": ok}})
    print(f"wrote {args.out}", file=sys.stderr)
    return 0
