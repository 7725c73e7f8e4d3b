"""One input of a batch: read, render the way ``render`` does, write the
outputs asked for (each atomically), and say what happened as a manifest
record. ``render_file`` is the function a process pool or a Dask cluster
runs: a plain function of a picklable ``Task``, returning a plain dict.

A file that cannot be read or rendered is a ``failed`` record with its
reason in one line; it never raises, except for an interrupt.
"""
from __future__ import annotations

import contextlib
import functools
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from live import __version__
from live.body.rig import Rig
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.corpus.atomic import write_atomic
from live.corpus.heap import keep_freed_memory
from live.corpus.manifest import FAILED, OK, Record
from live.errors import LiveMotionError, MidiFileError
from live.midi.song import load_song
from live.motion.params import MotionParams
from live.render.npz import piece_npz
from live.render.piece import Piece, piece_bvh, piece_json, render_piece
from live.segmentation.objective import SegmentParams

# format -> what makes its bytes; the order is the order they are written in
FORMATS: dict[str, Callable[[Piece], str | bytes]] = {
    "bvh": piece_bvh,
    "json": piece_json,
    "npz": piece_npz,
}
REASON_CHARS = 300       # a reason is one line, and a short one


@dataclass(frozen=True, slots=True)
class Settings:
    """What every file of a batch is rendered with (render's flags)."""

    fps: float = 60.0
    rig: str = "adult"
    preset: str | None = None
    melody: int | str = "auto"
    rhythm: int | str = "auto"
    config: str | None = None
    config_digest: str = ""      # of the config file's text: an edited config renders again

    def as_json(self) -> dict[str, Any]:
        doc = asdict(self)
        doc["version"] = __version__
        return doc


@dataclass(frozen=True, slots=True)
class Task:
    input: str                  # the source, as the manifest names it
    out: str                    # the output folder
    stem: str                   # the outputs' path under it, without a suffix
    formats: tuple[str, ...]
    settings: Settings

    def output(self, fmt: str) -> str:
        """An output's path under the output folder (as the manifest lists it)."""
        return f"{self.stem}.{fmt}"


@functools.lru_cache(maxsize=4)
def _setup(settings: Settings) -> tuple[dict[str, Any], MotionParams, Rig, SegmentParams]:
    """The config, params and rig, read once per process (a YAML costs ~50 ms);
    the allocator set for many files in a row (live.corpus.heap)."""
    keep_freed_memory()
    config = load_config(settings.config)
    return (config, MotionParams.from_config(config, settings.preset), load_rig(settings.rig),
            SegmentParams.from_config(config))


def prepare(settings: Settings) -> None:
    """Read what every file of ``settings`` needs now, in this process, so that
    workers forked from it start with it (a fault in it is each file's to
    report, as ``render_file`` does)."""
    with contextlib.suppress(Exception):
        _setup(settings)


def one_line(err: BaseException) -> str:
    """Why a file failed, in one short line."""
    if isinstance(err, MidiFileError):
        text = err.cause
    elif isinstance(err, LiveMotionError):
        text = str(err)
    else:                       # not a refusal of the package: name the kind, it may be a bug
        text = f"{type(err).__name__}: {err}"
    text = " ".join(text.split()) or type(err).__name__
    return text if len(text) <= REASON_CHARS else text[:REASON_CHARS - 3] + "..."


def record(task: Task, status: str, started: float, reason: str | None = None,
           piece: Piece | None = None, outputs: list[str] | None = None) -> Record:
    return {
        "input": task.input,
        "status": status,
        "reason": reason,
        "outputs": outputs or [],
        "duration_s": None if piece is None else round(piece.song.duration_s, 6),
        "notes": None if piece is None else len(piece.song.notes),
        "segments": None if piece is None else len(piece.segments),
        "frames": None if piece is None else piece.frames,
        "seconds": round(time.perf_counter() - started, 4),
        "settings": task.settings.as_json(),
    }


def render_file(task: Task) -> Record:
    """Render ``task``'s file and write its outputs; its manifest record."""
    started = time.perf_counter()
    piece = None
    try:
        config, params, rig, seg_params = _setup(task.settings)
        song = load_song(task.input, task.settings.melody, task.settings.rhythm, config)
        piece = render_piece(song, rig, params, seg_params, task.settings.fps)
        written = []
        for fmt in task.formats:
            write_atomic(Path(task.out) / task.output(fmt), FORMATS[fmt](piece))
            written.append(task.output(fmt))
    except Exception as err:    # a broken file (or one that finds a bug): its record, and on
        return record(task, FAILED, started, one_line(err), piece)
    return record(task, OK, started, piece=piece, outputs=written)
