"""Render a MIDI file (or 'demo') offline: a BVH of the avatar's motion, and on
request a plot of the right hand's trajectories (like the paper's Figure 10)
and a JSON trace (the segmentation, per-frame wrist and head positions, the
keyframes)."""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from live.body.rig import DEFAULT_RIG
from live.body.rigs import load_rig
from live.commands import checks
from live.commands.checks import (
    Bounded,
    InputFile,
    Name,
    OutputFile,
    OutputFolder,
    RigArg,
    Size,
    output_file_problem,
    refuse_output,
)
from live.commands.outputs import save_all
from live.commands.progress import Progress
from live.commands.segment import add_song_arguments
from live.config.loader import load_config
from live.errors import OutputError, UsageError
from live.midi.notes import METRE, RHYTHM
from live.midi.song import load_song
from live.motion.params import MotionParams
from live.render.offline import frame_count
from live.render.piece import piece_bvh, piece_faces, piece_json, render_piece
from live.render.plot import require_matplotlib
from live.segmentation.objective import SegmentParams
from live.segmentation.report import beat_counts
from live.view.video import (
    VideoError,
    add_video_arguments,
    check_video,
    export_video,
    wants_video,
)

PROGRESS_MIN_FRAMES = 3000     # shorter renders finish before a bar is worth drawing
FPS = Bounded(1.0, 1000.0)     # an offline frame rate (the live one is live.fps)
PLOT_SEGMENTS = Bounded(1, 64, integer=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_song_arguments(parser)
    parser.add_argument("-o", "--output", type=OutputFile(), metavar="OUT.bvh",
                        help="the BVH to write (default: the input's name with .bvh)")
    parser.add_argument("--fps", type=FPS, default=60.0, help="frame rate (default: 60)")
    parser.add_argument("--rig", type=RigArg(), default=DEFAULT_RIG, metavar="NAME|PATH",
                        help="adult, child, tall, or a rig YAML file (default: adult)")
    parser.add_argument("--preset", type=Name("motion.preset"), metavar="NAME", help="a motion preset from the config")
    parser.add_argument("--plot", type=OutputFile(), metavar="OUT.png", help="draw the first segments' trajectories")
    parser.add_argument("--plot-segments", type=PLOT_SEGMENTS, default=6, metavar="N",
                        help="how many segments the plot shows (default: 6)")
    parser.add_argument("--json", type=OutputFile(), metavar="OUT.json", help="write the JSON trace")
    add_video_arguments(parser, output_file=OutputFile(), output_folder=OutputFolder(),
                        input_file=InputFile("SoundFont file"),
                        size=Size("view.video_width", "view.video_height"))


def default_output(file: str) -> Path:
    return Path(Path(file).stem + ".bvh")


def check_plot_format(path: str) -> None:
    """A plot's name must end in a format matplotlib writes (or in none: PNG)."""
    require_matplotlib()
    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        return
    from matplotlib.backend_bases import FigureCanvasBase
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise UsageError(f"--plot {path}: matplotlib writes no .{suffix} "
                         f"(it writes {', '.join(sorted(formats))})")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    config = load_config(args.config)
    params = MotionParams.from_config(config, args.preset)
    rig = load_rig(args.rig)
    song = load_song(args.file, args.melody, args.rhythm, config)
    out = Path(args.output) if args.output else default_output(args.file)
    if not args.output:
        refuse_output("-o/--output (by default)", out, output_file_problem(out))
    if args.plot:
        check_plot_format(args.plot)
    check_video(args, song, config)   # a bad size or a missing ffmpeg fails before any rendering
    checks.start_work()
    seg_params = SegmentParams.from_config(config)
    frames = frame_count(song.duration_s, args.fps)
    stderr_tty = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    progress = Progress(sys.stderr, "rendering", stderr_tty and frames >= PROGRESS_MIN_FRAMES)
    piece = render_piece(song, rig, params, seg_params, args.fps, progress)
    plan, segments, rendered, alignment = piece.plan, piece.segments, piece.rendered, piece.alignment

    def plot_image() -> bytes:
        from live.render.plot import plot_trajectories
        title = (f"{Path(song.path).name}: right hand, first segments "
                 f"(rig {rig.name}, preset {params.preset})")
        with tempfile.TemporaryDirectory(prefix="live-motion-plot-") as tmp:
            drawn = Path(tmp) / f"plot{Path(args.plot).suffix}"
            plot_trajectories(plan, song.notes, drawn, title, count=args.plot_segments)
            return drawn.read_bytes()

    # each output is made and written in turn; one that cannot be written is
    # kept aside and reported, and the others are still written
    writes: list[tuple[str, str | Path, Callable[[], str | bytes]]] = [
        ("-o/--output", out, lambda: piece_bvh(piece))]
    if args.json:
        writes.append(("--json", args.json, lambda: piece_json(piece)))
    if args.plot:
        writes.append(("--plot", args.plot, plot_image))
    wrote, failed = save_all(writes)
    if wants_video(args):
        from live.view.params import gui_params
        try:
            video_lines = export_video(args, song, rig, rendered.pose, args.fps, config=config,
                                       segments=segments, params=gui_params(config),
                                       faces=piece_faces(piece))
            wrote += [line.removeprefix("wrote ") for line in video_lines]
        except VideoError as err:   # checked up front: what fails now failed while writing
            failed.append(str(err))
    elapsed = time.perf_counter() - started
    print(f"{song.path}: melody ch {song.melody_channel}, rhythm ch {song.rhythm_channel} "
          f"({song.rhythm_source}), {len(segments)} segments, {piece.frames} frames at "
          f"{args.fps:g} fps ({song.duration_s:.1f} s), rig {rig.name}, preset {params.preset}")
    counts = beat_counts(song.notes)
    score = "-" if alignment.score is None else f"{alignment.score:.2f}"
    print(f"beats: {counts[RHYTHM]} from the rhythm part, {counts[METRE]} from the metre; "
          f"beat alignment {score} ({alignment.kinematic_beats} kinematic beats)")
    if wrote:
        print(f"wrote {', '.join(wrote)} in {elapsed:.2f} s")
    if failed:
        raise OutputError("; ".join(failed))
    return 0
