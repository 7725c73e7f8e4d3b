"""Quality against latency: real pieces replayed through the daemon's performer
(``build_performers``, fed message by message on a simulated clock, frames
sampled at the render clock as the frame thread samples them) at several
look-aheads, as ``live.follow`` auto picks the planner for each. For each:
segments per minute against offline, the DP cost gap, alternation, the share
of sweeps whose heights keep pitch order, beat stops a 60 fps viewer sees,
the largest frame-to-frame wrist step, reversals inside a sweep, and when a
note's cue and keyframe reach the output. ``--plot`` draws the figures
against the look-ahead (needs matplotlib).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from live.bench.follow_replay import measure, replay
from live.bench.stats import table, write_json
from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Numbers, OutputFile
from live.config.loader import load_config
from live.midi.smf import read_midi
from live.midi.song import DEMO_FILE

DATA = Path(__file__).resolve().parent.parent.parent / "tests" / "data" / "midi" / "permissive"
# the demo and two real pieces the goals are stated on, where the project's test data is at hand
PIECES = ("demo", str(DATA / "folk_reel_sally_gardens_cre.mid"),
          str(DATA / "ragtime_joplin_entertainer_tonejs.mid"))
COLUMNS = (("segment_ratio", "seg x offline"), ("cost_gap", "cost gap"),
           ("alternation", "altern."), ("pitch_order", "pitch order"),
           ("beat_stops_seen", "stops seen"), ("max_step_m", "max step m"),
           ("reversals", "reversals"), ("cue_latency_max_s", "cue s max"),
           ("keyframe_latency_max_s", "keyframe s max"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--files", type=Numbers(MidiFile()), default=None,
                        metavar="FILE,...",
                        help="pieces to replay (default: the demo and two real pieces if present)")
    parser.add_argument("--lookaheads", type=Numbers(Bounded(0.05, 60.0)),
                        default="0.1,0.25,0.5,1,2,4", metavar="S,...")
    parser.add_argument("--follow", choices=("auto", "score", "live"), default=None,
                        help="the planner (default: live.follow, auto)")
    parser.add_argument("--plot", type=OutputFile(), metavar="FILE.png",
                        help="the figures against the look-ahead")


def run(args: argparse.Namespace) -> int:
    config = load_config()
    files = args.files or [p for p in PIECES if p == "demo" or Path(p).exists()]
    for name in files:                  # a file that is no MIDI is refused before the work
        read_midi(str(DEMO_FILE) if name == "demo" else name)
    if args.plot:
        from live.render.plot import require_matplotlib
        require_matplotlib()
    checks.start_work()
    doc: dict = {"lookaheads": list(args.lookaheads), "pieces": {}}
    for name in files:
        path = str(DEMO_FILE) if name == "demo" else name
        rows = []
        results = []
        for lookahead in args.lookaheads:
            run_ = replay(path, lookahead, config, follow=args.follow)
            figures = {"mode": run_.mode, **measure(run_)}
            results.append(figures)
            rows.append([lookahead, run_.mode, *(figures[key] for key, _ in COLUMNS)])
            print(f"  {Path(name).name} look-ahead {lookahead:g} s done", file=sys.stderr)
        doc["pieces"][name] = results
        print(f"\n{Path(name).name}:")
        print(table(["look-ahead s", "planner", *(label for _, label in COLUMNS)], rows))
    write_json(args.out, doc)
    if args.plot:
        _plot(doc, args.plot)
    return 0


def _plot(doc: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = ("segment_ratio", "pitch_order", "beat_stops_seen", "max_step_m")
    fig, axes = plt.subplots(1, len(shown), figsize=(4 * len(shown), 3.2))
    for name, results in doc["pieces"].items():
        xs = [r["lookahead_s"] for r in results]
        for ax, key in zip(axes, shown, strict=True):
            ax.plot(xs, [r[key] for r in results], marker="o", label=Path(name).stem[:24])
    for ax, key in zip(axes, shown, strict=True):
        ax.set_xscale("log")
        if key in ("pitch_order", "beat_stops_seen"):
            ax.set_ylim(0.0, 1.05)            # shares: the whole scale, so a 1% dip reads as one
        ax.set_xlabel("look-ahead (s)")
        ax.set_title(dict(COLUMNS)[key])
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
