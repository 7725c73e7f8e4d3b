"""Read a MIDI file and print its DP segmentation (a table, or JSON with --json)."""
from __future__ import annotations

import argparse
import json
import sys

from live.commands import checks
from live.commands.checks import InputFile, MidiFile, Setting
from live.config.loader import load_config
from live.midi.song import load_song, resolve_path
from live.segmentation.dp import segment_notes, total_cost
from live.segmentation.objective import SegmentParams
from live.segmentation.online import simulate_online
from live.segmentation.report import segment_report, segment_table


def add_song_arguments(parser: argparse.ArgumentParser) -> None:
    """FILE, --melody, --rhythm, --config: shared by segment and render."""
    parser.add_argument("file", type=MidiFile(), metavar="FILE", help="a MIDI file, or 'demo'")
    add_channel_arguments(parser)


def add_channel_arguments(parser: argparse.ArgumentParser) -> None:
    """--melody, --rhythm, --config: how a file is read (segment, render, batch)."""
    parser.add_argument("--melody", type=Setting("midi.melody_channel"), default="auto",
                        metavar="CH|auto")
    parser.add_argument("--rhythm", type=Setting("midi.rhythm_channel"), default="auto",
                        metavar="CH|auto")
    parser.add_argument("--config", type=InputFile("config file", text=True), metavar="PATH",
                        help="a config file over the defaults")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_song_arguments(parser)
    parser.add_argument("--online", action="store_true",
                        help="segment as the live daemon would, notes arriving in time: the DP's "
                             "commits, and beside them the sweeps its performer plays at that look-ahead")
    parser.add_argument("--lookahead", type=Setting("live.lookahead_s"), metavar="SECONDS",
                        help="look-ahead for --online (default: live.lookahead_s)")
    parser.add_argument("--json", action="store_true", help="one JSON document on stdout")


def run(args: argparse.Namespace) -> int:
    config = load_config(args.config)
    song = load_song(args.file, args.melody, args.rhythm, config)
    checks.start_work()
    params = SegmentParams.from_config(config).for_notes(song.notes)
    offline = segment_notes(song.notes, params)
    segments = offline
    online_info = None
    if args.online:
        lookahead = args.lookahead if args.lookahead is not None else config["live"]["lookahead_s"]
        beat_window = config["midi"]["beat_window_s"]
        online, stats = simulate_online(song.notes, params, lookahead, beat_window)
        segments = tuple(online)
        online_info = {
            "lookahead_s": lookahead,
            "exact_commits": stats.exact_commits,
            "forced_commits": stats.forced_commits,
            "offline_total_cost": round(total_cost(offline), 9),
            "gap": round(total_cost(segments) - total_cost(offline), 9),
            "performed": performed(args.file, song, lookahead, config),
        }
    if args.json:
        doc = segment_report(song, segments, params)
        if online_info:
            doc["online"] = online_info
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(segment_table(song, segments))
        if online_info:
            print(f"\nonline, look-ahead {online_info['lookahead_s']} s:"
                  f" {online_info['forced_commits']} forced commits,"
                  f" cost gap to offline {online_info['gap']:+.4f}")
            played = online_info["performed"]
            print(f"performed ({played['mode']} follow): {len(played['sweeps'])} sweeps where the DP "
                  f"committed {len(segments)}, cost gap {played['cost_gap']:+.4f}")
            print(f"{'sweep':>5} {'start s':>9} {'notes':>11}  pitches")
            for k, sweep in enumerate(played["sweeps"]):
                print(f"{k:5d} {sweep['start_s']:9.3f} {sweep['start']:5d}-{sweep['end'] - 1:<5d}  "
                      + " ".join(str(p) for p in sweep["pitches"]))
    return 0


def performed(file: str, song, lookahead_s: float, config) -> dict:
    """What the daemon's performer plays at this look-ahead (the file replayed
    into it on a simulated clock, live/bench/follow_replay.py): its sweeps,
    each with the note it opens on, its start time and its pitches."""
    from live.bench.follow_replay import replay  # the performer and its kernels: --online only
    run_ = replay(str(resolve_path(file)), lookahead_s, config)
    notes = song.notes
    bounds = sorted({b for b in run_.boundaries if 0 <= b < len(notes)})
    ends = [*bounds[1:], len(notes)]
    sweeps = [{"start": a, "end": b, "start_s": round(notes[a].onset_s, 6),
               "pitches": [n.pitch for n in notes[a:b] if not n.is_rest]}
              for a, b in zip(bounds, ends, strict=True) if b > a]
    gap = run_.sweep_cost - run_.offline_cost
    return {"mode": run_.mode, "sweeps": sweeps, "cost_gap": round(gap, 9)}
