"""Render a corpus of MIDI files to a motion data set: for each input file a
BVH, a JSON trace and an .npz of per-frame joint rotations and positions
(docs/DATASET.md), laid out under --out as the inputs are, with
OUT/manifest.jsonl saying what became of each file. A broken file is recorded
with its reason and the batch goes on; running the same command again skips
what is done."""
from __future__ import annotations

import argparse
import hashlib
import os
import signal
import sys
from pathlib import Path

from live.body.rig import DEFAULT_RIG
from live.body.rigs import load_rig
from live.commands import checks
from live.commands.checks import (
    Bounded,
    CorpusInput,
    Name,
    OutputFolder,
    RigArg,
    Words,
)
from live.commands.progress import Progress
from live.commands.render import FPS
from live.commands.segment import add_channel_arguments
from live.config.loader import load_config
from live.corpus import (
    FORMATS,
    Settings,
    connect,
    discover,
    require_dask,
    run_batch,
    runner_for,
)
from live.errors import UsageError
from live.motion.params import MotionParams

JOBS = Bounded(1, 4096, integer=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("inputs", nargs="+", type=CorpusInput(), metavar="INPUT",
                        help="a folder (searched for .mid/.midi/.kar at any depth), a glob, "
                             "a list file (.txt: one path a line) or a MIDI file")
    parser.add_argument("--out", required=True, type=OutputFolder(), metavar="DIR",
                        help="where the outputs and manifest.jsonl go")
    parser.add_argument("--formats", type=Words(tuple(FORMATS)), default=tuple(FORMATS),
                        metavar="LIST", help=f"which outputs (default: {','.join(FORMATS)})")
    parser.add_argument("--fps", type=FPS, default=60.0, help="frame rate (default: 60)")
    parser.add_argument("--rig", type=RigArg(), default=DEFAULT_RIG, metavar="NAME|PATH",
                        help="adult, child, tall, or a rig YAML file (default: adult)")
    parser.add_argument("--preset", type=Name("motion.preset"), metavar="NAME",
                        help="a motion preset from the config")
    add_channel_arguments(parser)
    parser.add_argument("--jobs", type=JOBS, default=os.cpu_count() or 1, metavar="N",
                        help="worker processes (default: the machine's cores, %(default)s)")
    parser.add_argument("--dask", type=Name(), metavar="ADDRESS",
                        help="run on the dask.distributed scheduler at ADDRESS "
                             "(the extra [cluster]) instead of --jobs")
    parser.add_argument("--retry-failed", action="store_true",
                        help="try the files that failed in an earlier run again")


def config_digest(path: str | None) -> str:
    return "" if path is None else hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt    # a SIGTERM stops the batch as Ctrl-C does: nothing half-written


def run(args: argparse.Namespace) -> int:
    # the config, the preset and the rig are read now: a wrong one is one line before any file
    config = load_config(args.config)
    MotionParams.from_config(config, args.preset)
    load_rig(args.rig)
    settings = Settings(fps=args.fps, rig=args.rig, preset=args.preset, melody=args.melody,
                        rhythm=args.rhythm,
                        config=None if args.config is None else os.path.abspath(args.config),
                        config_digest=config_digest(args.config))
    sources = discover(args.inputs, args.out)
    if not sources:
        raise UsageError(f"no MIDI files in {' '.join(args.inputs)}")
    if args.dask:
        require_dask()
    checks.start_work()
    client = connect(args.dask) if args.dask else None
    tty = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    progress = Progress(sys.stderr, "batch", tty, unit="files", rate=True)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        summary = run_batch(sources, args.out, args.formats, settings,
                            runner_for(args.jobs, client), args.retry_failed,
                            on_record=lambda _record, done, total: progress(done, total))
    finally:
        signal.signal(signal.SIGTERM, previous)
        if client is not None:
            client.close()
    rate = summary.ok / summary.seconds if summary.seconds > 0 else 0.0
    where = f"on {args.dask}" if args.dask else f"{args.jobs} job{'s' if args.jobs > 1 else ''}"
    print(f"{summary.inputs} files: {summary.ok} ok, {summary.failed} failed, "
          f"{summary.skipped} skipped (done before); {summary.music_s / 3600:.2f} h of music "
          f"in {summary.seconds:.1f} s ({rate:.2f} files/s, {where}); {summary.manifest}")
    if summary.interrupted:
        if progress.drawn:
            sys.stderr.write("\n")          # the bar's line, cut short
        print(f"interrupted: {summary.left} files left; the same command goes on from here",
              file=sys.stderr)
        return 130
    return 0
