"""Segmentation benchmark: the paper's O(n^3) reference against the production
prefix DP on the same notes (real music, the demo tiled), production alone up
to 100k notes, and the online segmenter's cost per pushed note."""
from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from typing import TypeVar

from live.bench.stats import summary, table, write_json
from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Numbers
from live.config.loader import load_config
from live.midi.notes import Note
from live.midi.song import load_song
from live.segmentation.dp import best_boundaries, segment_notes, total_cost
from live.segmentation.objective import SegmentParams
from live.segmentation.online import OnlineSegmenter
from live.segmentation.reference import interval_dp

T = TypeVar("T")
NOTES = Bounded(1, 10_000_000, integer=True)
REPEATS = Bounded(1, 1000, integer=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--file", type=MidiFile(), default="demo",
                        help="the music to tile (default: demo)")
    # the reference DP is O(n^3): a few thousand notes already take minutes
    parser.add_argument("--reference-sizes", type=Numbers(Bounded(1, 2000, integer=True)),
                        default="100,200,400")
    parser.add_argument("--sizes", type=Numbers(NOTES), default="1000,10000,100000")
    parser.add_argument("--online-notes", type=NOTES, default=20000)
    parser.add_argument("--repeats", type=REPEATS, default=5)


def tiled(notes: tuple[Note, ...], n: int) -> list[Note]:
    """``n`` notes: the piece repeated end to end, onsets shifted to keep time."""
    span = notes[-1].end_s - notes[0].onset_s + 1.0
    out: list[Note] = []
    k = 0
    while len(out) < n:
        shift = k * span
        out.extend(replace(x, onset_s=x.onset_s + shift) for x in notes[: n - len(out)])
        k += 1
    return out


def timed(fn: Callable[[], T], repeats: int) -> tuple[float, T]:
    """The best time of ``repeats`` calls (at least one) and the last result."""
    t0 = time.perf_counter()
    result = fn()
    best = time.perf_counter() - t0
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def run(args: argparse.Namespace) -> int:
    config = load_config()
    song = load_song(args.file, config=config)
    checks.start_work()
    base = SegmentParams.from_config(config).for_notes(song.notes)
    doc: dict = {"file": args.file, "params": base.as_json(), "reference": [], "production": []}

    rows = []
    for n in args.reference_sizes:
        notes = tiled(song.notes, n)
        t_ref, (_, ref_cost) = timed(partial(interval_dp, notes, base), 1)
        t_prod, segs = timed(partial(segment_notes, notes, base), args.repeats)
        prod_cost = total_cost(segs)
        same = abs(prod_cost - ref_cost) <= 1e-9 * max(1.0, abs(ref_cost))
        rows.append([n, t_ref * 1e3, t_prod * 1e3, t_ref / t_prod, ref_cost, prod_cost, same])
        doc["reference"].append({"n": n, "reference_s": t_ref, "production_s": t_prod,
                                 "speedup": t_ref / t_prod, "reference_cost": ref_cost,
                                 "production_cost": prod_cost, "same_cost": same})
        print(f"  reference n={n} done", file=sys.stderr)
    print("Reference (Figure 2, O(n^3)) vs production (prefix DP), same notes:")
    print(table(["n", "ref ms", "prod ms", "speedup", "ref cost", "prod cost", "same"], rows))

    rows = []
    for n in args.sizes:
        notes = tiled(song.notes, n)
        t_dp, _ = timed(partial(best_boundaries, notes, base), args.repeats)
        t_all, _ = timed(partial(segment_notes, notes, base), args.repeats)
        rows.append([n, t_all * 1e3, n / t_all, t_dp * 1e3])
        doc["production"].append({"n": n, "seconds": t_all, "notes_per_s": n / t_all,
                                  "dp_only_s": t_dp})
    print(f"\nProduction DP alone (best of {args.repeats}):")
    print(table(["n", "total ms", "notes/s", "DP only ms"], rows))

    notes = tiled(song.notes, args.online_notes)
    rows = []
    doc["online"] = []
    for max_notes in (12, 24, 48):
        params = replace(base, max_notes=max_notes)
        seg = OnlineSegmenter(params)
        samples = []
        clock = time.perf_counter_ns
        for note in notes:
            t0 = clock()
            seg.push(note)
            samples.append((clock() - t0) / 1e3)
        seg.flush()
        s = summary(samples)
        rows.append([max_notes, s["median"], s["p99"], s["max"], seg.stats.window_max])
        doc["online"].append({"max_notes": max_notes, "per_note_us": s,
                              "window_max": seg.stats.window_max})
    print(f"\nOnline segmenter, per pushed note ({len(notes)} notes, microseconds):")
    print(table(["max_notes", "median us", "p99 us", "max us", "window max"], rows))

    write_json(args.out, doc)
    print(f"\nwrote {args.out}")
    return 0
