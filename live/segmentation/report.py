"""The ``segment --json`` document: a Song and its segmentation as plain data."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from live.midi.notes import METRE, RHYTHM, Note
from live.midi.song import Song
from live.segmentation.dp import Segment, total_cost
from live.segmentation.objective import SegmentParams


def segment_report(song: Song, segments: Sequence[Segment],
                   params: SegmentParams) -> dict[str, Any]:
    return {
        "file": song.path,
        "melody_channel": song.melody_channel,
        "rhythm_channel": song.rhythm_channel,
        "rhythm_source": song.rhythm_source,
        "tempo_bpm": round(song.tempo_bpm, 3),
        "beats": beat_counts(song.notes),
        "duration_s": round(song.duration_s, 6),
        "notes": [n.as_json() for n in song.notes],
        "segments": [s.as_json() for s in segments],
        "total_cost": round(total_cost(segments), 9),
        "params": params.as_json(),
    }


def beat_counts(notes: Sequence[Note]) -> dict[str, int]:
    """How many beats each source gave: the rhythm part, or the metre."""
    return {source: sum(1 for n in notes if n.is_beat and n.beat_from == source)
            for source in (RHYTHM, METRE)}


def end_kind(segment: Segment) -> str:
    last = segment.notes[-1]
    return "rest" if last.is_rest else ("beat" if last.is_beat else "-")


def segment_table(song: Song, segments: Sequence[Segment]) -> str:
    """A readable table of segments, one line each."""
    head = (f"{song.path}: melody ch {song.melody_channel}, rhythm ch {song.rhythm_channel}"
            f" ({song.rhythm_source}), {song.tempo_bpm:.1f} bpm, {len(song.notes)} notes,"
            f" {len(segments)} segments, total cost {total_cost(segments):.4f}")
    lines = [head, "",
             "  #   notes      time (s)         D16  ends   f1    f2    f3    f4    cost"]
    for k, s in enumerate(segments):
        f1, f2, f3, f4 = s.terms
        lines.append(
            f"{k:3d}  {s.start:4d}-{s.end - 1:<4d}  {s.start_s:7.2f}-{s.end_s:<7.2f}"
            f"  {s.duration:5.1f}  {end_kind(s):5s}  {f1:.2f}  {f2:.2f}  {f3:.2f}  {f4:.2f}"
            f"  {s.cost:.4f}")
    return "\n".join(lines)
