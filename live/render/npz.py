"""A rendered piece as a compact ``.npz`` for data sets (docs/DATASET.md):
per-frame local rotations, root positions and joint positions, the skeleton
(names, parents, rest offsets, end sites), and the music it moved to (the
notes, the beats, the segments).

The archive's bytes depend only on the arrays (each member stamped
1980-01-01, the arrays in a fixed order), so the same render written twice,
by a process pool or by a Dask cluster, is the same file.
"""
from __future__ import annotations

import io
import zipfile
from collections.abc import Mapping

import numpy as np

from live.render.piece import Piece

FORMAT_VERSION = 1
FRAME_DTYPE = np.float32       # micrometres and 1e-7 of a unit quaternion: ample, half the size
_STAMP = (1980, 1, 1, 0, 0, 0)     # the earliest a zip member can carry


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """``arrays`` as a deflated ``.npz`` that ``np.load`` reads, the same
    bytes for the same arrays (``np.savez`` stamps each member with the
    current time)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_STAMP)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with archive.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asarray(array), allow_pickle=False)
    return buf.getvalue()


def piece_arrays(piece: Piece) -> dict[str, np.ndarray]:
    """The arrays of the data set's ``.npz``, in their order (docs/DATASET.md)."""
    rig, rendered, notes = piece.rig, piece.rendered, piece.song.notes
    tips = np.array([tip if tip is not None else (np.nan,) * 3 for tip in rig.end_sites],
                    dtype=FRAME_DTYPE)
    return {
        "format_version": np.array(FORMAT_VERSION, dtype=np.int32),
        "fps": np.array(piece.fps, dtype=np.float64),
        "duration_s": np.array(piece.song.duration_s, dtype=np.float64),
        "joints": np.array(rig.joints, dtype=np.str_),
        "parents": np.array(rig.parents, dtype=np.int32),
        "offsets": np.asarray(rig.offsets, dtype=FRAME_DTYPE),
        "end_sites": tips,
        "times_s": np.asarray(rendered.times, dtype=np.float64),
        "root_position": np.asarray(rendered.pose.root_position, dtype=FRAME_DTYPE),
        "rotations": np.asarray(rendered.pose.rotations, dtype=FRAME_DTYPE),
        "positions": np.asarray(rendered.positions, dtype=FRAME_DTYPE),
        "note_onset_s": np.array([n.onset_s for n in notes], dtype=np.float64),
        "note_duration_s": np.array([n.duration_s for n in notes], dtype=np.float64),
        "note_pitch": np.array([-1 if n.pitch is None else n.pitch for n in notes], dtype=np.int16),
        "note_velocity": np.array([n.intensity for n in notes], dtype=np.int16),
        "note_is_beat": np.array([n.is_beat for n in notes], dtype=bool),
        "note_is_rest": np.array([n.is_rest for n in notes], dtype=bool),
        "beats_s": np.array([n.onset_s for n in notes if n.is_beat], dtype=np.float64),
        "segments": np.array([(s.start, s.end) for s in piece.segments],
                             dtype=np.int32).reshape(-1, 2),
        "segment_s": np.array([(s.start_s, s.end_s) for s in piece.segments],
                              dtype=np.float64).reshape(-1, 2),
        "melody_channel": np.array(piece.song.melody_channel, dtype=np.int16),
        "rhythm_channel": np.array(piece.song.rhythm_channel, dtype=np.int16),
    }


def piece_npz(piece: Piece) -> bytes:
    return npz_bytes(piece_arrays(piece))
