"""Quality against latency: real pieces replayed through the daemon's performer
(``build_performers``, fed message by message on a simulated clock, frames
sampled at the render clock as the frame thread samples them) at several
look-aheads, as ``live.follow`` auto picks the planner for each. For each:
segments per minute against offline, the DP cost gap, alternation, the share
of sweeps whose heights keep pitch order, beat stops a 60 fps viewer sees,
the largest frame-to-frame wrist step, reversals inside a sweep, and when a
note's cue and keyframe reach the output, and the right wrist's RMS
distance from the offline render. ``--plot`` draws the figures against the
look-ahead (needs matplotlib).

``--played-at BPM,...``: the player's tempo (docs/DESIGN.md §1). Each piece is
rewritten at each tempo and played as from a keyboard (no MIDI clock, no
tempo map), once with the tempo given (``--bpm``) and once heard from the
onsets (``--tempo auto``), against the offline render of the rewritten file,
which knows its tempo. ``rho_ref`` is pinned to the offline piece's, so what
differs is the tempo alone. A look-ahead of ``piece`` is one longer than the
piece (nothing is forced).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

from live.bench.follow_replay import measure, replay, with_offline_rho_ref
from live.bench.stats import table, write_json
from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Numbers, OutputFile
from live.config.loader import load_config
from live.midi.edits import retempoed
from live.midi.smf import read_midi
from live.midi.song import DEMO_FILE, load_song

DATA = Path(__file__).resolve().parent.parent.parent / "tests" / "data" / "midi" / "permissive"
# the demo and two real pieces the goals are stated on, where the project's test data is at hand
PIECES = ("demo", str(DATA / "folk_reel_sally_gardens_cre.mid"),
          str(DATA / "ragtime_joplin_entertainer_tonejs.mid"))
COLUMNS = (("segment_ratio", "seg x offline"), ("cost_gap", "cost gap"),
           ("alternation", "altern."), ("pitch_order", "pitch order"),
           ("beat_stops_seen", "stops seen"), ("max_step_m", "max step m"),
           ("reversals", "reversals"), ("cue_latency_max_s", "cue s max"),
           ("keyframe_latency_max_s", "keyframe s max"), ("offline_rms_m", "rh m from offline"))
TEMPO_COLUMNS = (("segment_ratio", "seg x offline"), ("cost_gap", "cost gap"),
                 ("offline_rms_m", "rh m from offline"))
WHOLE = "piece"          # a look-ahead longer than the piece
WHOLE_PAST_S = 5.0       # ... by this much


def _lookahead(text: str) -> float | str:
    return WHOLE if text == WHOLE else Bounded(0.05, 60.0)(text)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--files", type=Numbers(MidiFile()), default=None,
                        metavar="FILE,...",
                        help="pieces to replay (default: the demo and two real pieces if present)")
    parser.add_argument("--lookaheads", type=Numbers(_lookahead),
                        default="0.1,0.25,0.5,1,2,4", metavar="S,...",
                        help=f"look-aheads in seconds; {WHOLE!r}: longer than the piece")
    parser.add_argument("--follow", choices=("auto", "score", "live"), default=None,
                        help="the planner (default: live.follow, auto)")
    parser.add_argument("--played-at", type=Numbers(Bounded(20.0, 400.0)), metavar="BPM,...",
                        help="each piece rewritten at these tempi and played without clock, "
                             "the tempo given (--bpm) and heard (--tempo auto)")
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
    if args.played_at:
        return _played_at(args, config, files, doc)
    for name in files:
        path = str(DEMO_FILE) if name == "demo" else name
        rows = []
        results = []
        for lookahead in args.lookaheads:
            if lookahead == WHOLE:
                lookahead = load_song(path, config=config).duration_s + WHOLE_PAST_S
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


def _played_at(args: argparse.Namespace, config: dict[str, Any], files: list[str],
               doc: dict) -> int:
    doc["played_at"] = list(args.played_at)
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            source = str(DEMO_FILE) if name == "demo" else name
            rows, results = [], []
            for bpm in args.played_at:
                path = str(retempoed(source, Path(tmp) / f"at{bpm:g}.mid", bpm))
                song = load_song(path, config=config)
                pinned = with_offline_rho_ref(config, path)
                for lookahead in args.lookaheads:
                    seconds = song.duration_s + WHOLE_PAST_S if lookahead == WHOLE else lookahead
                    for tempo in (bpm, "auto"):
                        run_ = replay(path, seconds, pinned, follow=args.follow, tempo=tempo)
                        figures = {"mode": run_.mode, "played_at": bpm, "lookahead": lookahead,
                                   "tempo": "given" if tempo == bpm else "heard", **measure(run_)}
                        results.append(figures)
                        rows.append([bpm, lookahead, figures["tempo"], run_.mode,
                                     *(figures[key] for key, _ in TEMPO_COLUMNS)])
                print(f"  {Path(name).name} at {bpm:g} bpm done", file=sys.stderr)
            doc["pieces"][name] = results
            print(f"\n{Path(name).name}:")
            print(table(["bpm", "look-ahead s", "tempo", "planner",
                         *(label for _, label in TEMPO_COLUMNS)], rows))
    write_json(args.out, doc)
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
