"""The score performer at the default look-ahead and above it, on real pieces
fed message by message on a simulated clock (live/bench/follow_replay.py):
where the look-ahead covers the DP's decisions (the reel at 4 s) it plays the
offline segmentation; elsewhere the DP cost gap to offline does not grow with
the look-ahead, and a forced commit waits for the notes heard until shortly
before its segment (the demo at 4 s: 19 segments, was 22; offline 17)."""
from __future__ import annotations

from pathlib import Path

import pytest

from live.bench.follow_replay import replay
from live.config.loader import load_config
from live.midi.song import DEMO_FILE

DATA = Path(__file__).resolve().parent / "data" / "midi" / "permissive"
REEL = DATA / "folk_reel_sally_gardens_cre.mid"
UNCOVERED = {
    "demo": (DEMO_FILE, 2.5),                  # cost gap above offline at 4 s at most
    "william_and_nancy": (DATA / "folk_english_william_and_nancy_magenta.mid", 5.6),
    "entertainer": (DATA / "ragtime_joplin_entertainer_tonejs.mid", 6.7),
}


def _gap(path: Path, lookahead_s: float) -> tuple[int, int, float]:
    run = replay(str(path), lookahead_s, load_config(), follow="score")
    return len(set(run.boundaries)), run.offline_segments, run.sweep_cost - run.offline_cost


def test_the_reel_at_the_default_lookahead_plays_the_offline_segmentation():
    played, offline, gap = _gap(REEL, 4.0)
    assert played == offline and gap == pytest.approx(0.0, abs=1e-9), (played, offline, gap)


@pytest.mark.parametrize("piece", sorted(UNCOVERED))
def test_the_cost_gap_does_not_grow_with_the_lookahead(piece):
    path, most = UNCOVERED[piece]
    at4, at8 = _gap(path, 4.0), _gap(path, 8.0)
    assert at4[2] <= most, at4
    assert at8[2] <= at4[2] + 1e-9, (at4, at8)
