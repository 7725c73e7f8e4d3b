"""Run a benchmark: segment, render, live, view, follow or batch. Prints a table, writes JSON."""
from __future__ import annotations

import argparse
import importlib

from live.commands.checks import OutputFile

BENCHMARKS = {
    "segment": "reference vs production DP, offline throughput, online per-note cost",
    "render": "offline render speed and per-frame sample + IK cost",
    "live": "the live daemon: scheduling error, jitter and CPU over real JACK and UDP",
    "view": "draw time per frame of the avatar view",
    "batch": "files and music-hours per second of batch, --jobs 1 against --jobs 2",
    "follow": "motion quality against look-ahead: real pieces replayed through the performer",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", metavar="NAME", required=True)
    for name, help_text in BENCHMARKS.items():
        try:
            module = importlib.import_module(f"live.bench.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"live.bench.{name}":
                raise
            continue
        bench = sub.add_parser(name, help=help_text, description=module.__doc__)
        bench.add_argument("--out", type=OutputFile(), metavar="FILE.json", default=f"bench-{name}.json",
                           help="where to write the figures (default: %(default)s)")
        module.add_arguments(bench)
        bench.set_defaults(_bench=module.run)


def run(args: argparse.Namespace) -> int:
    return int(args._bench(args) or 0)
