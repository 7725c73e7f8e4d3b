"""``live-motion bench live`` on one short case: the table and the JSON fields,
with sane values (not speed bounds: the benchmark measures speed, tests do not
assert it). Also the pure figures it is built on."""
from __future__ import annotations

import json
import math

import mido
import numpy as np
import pytest

from live.bench import timing
from live.cli import main

pytestmark = pytest.mark.realtime


def test_grid_lateness_keeps_each_frame_in_its_slot():
    fps, period = 60.0, 1 / 60.0
    rng = np.random.default_rng(1)
    late = rng.exponential(0.0003, 600)
    late[[100, 200, 300]] = [0.8 * period, 0.6 * period, 0.3 * period]
    times = 5.0 + np.arange(600) * period + late
    origin, (got,) = timing.grid_lateness([np.delete(times, [50, 51])], fps)
    assert np.allclose(got, np.delete(late, [50, 51]) - late.min())
    assert origin == pytest.approx(5.0 + late.min())


def test_notes_are_grouped_as_the_tracker_groups_them_and_matched_in_order():
    on = lambda note: mido.Message("note_on", channel=0, note=note, velocity=90)  # noqa: E731
    off = lambda note: mido.Message("note_off", channel=0, note=note)  # noqa: E731
    sent = [(0.000, on(60)), (0.005, on(64)), (0.500, off(60)), (0.500, off(64)),
            (1.000, on(62)), (3.000, on(65)), (3.500, off(65))]
    onsets = timing.melody_onsets(sent, channel=0)
    assert [(o.sent, o.pitch) for o in onsets] == [(0.0, 64), (1.0, 62), (3.0, 65)]
    assert onsets[1].final == pytest.approx(3.0)       # ended by the next onset
    assert onsets[0].final == pytest.approx(0.5)
    events = [(1.004, 64), (2.009, 62), (4.01, 65)]
    matched, unmatched = timing.match_notes(onsets, events, lookahead_s=1.0)
    assert unmatched == 0
    assert [round(m.added_s * 1e3) for m in matched] == [4, 9, 10]


@pytest.mark.jack
def test_bench_live_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "bench-live.json"
    assert main(["bench", "live", "--seconds", "3", "--fps", "60", "--avatars", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "daemon" in text and "floor" in text and "added latency" in text
    doc = json.loads(out.read_text())
    (case,) = doc["cases"]
    assert case["fps"] == 60 and case["avatars"] == 1
    for who in ("daemon", "floor"):
        d = case[who]
        # of one core, 2 at most; /proc counts 10 ms ticks, and the floor may
        # spend less than one in 3 s
        assert 0.0 <= d["cpu_share"] < 2.0
        assert d["window_s"] == pytest.approx(3.0, abs=0.2)
        assert 0.8 * 180 <= d["frames_received"] <= 181         # 3 s at 60 fps
        for key in ("median_ms", "p99_ms", "max_ms"):
            assert 0.0 <= d["scheduling_error_ms"][key] < 1000.0
        grid = d["grid_lateness_ms"]
        assert 0.0 <= grid["median"] <= grid["p99"] <= grid["max"] < 1000.0
        assert d["interval_std_ms"] >= 0.0 and d["interval_abs_dev_ms"]["n"] > 100
    daemon = case["daemon"]
    assert daemon["cpu_share"] > 0.0
    assert daemon["thread_failures"] == 0 and daemon["messages"] > 0
    lat = daemon["latency"]
    assert lat["notes"] >= 1 and lat["unmatched_events"] == 0
    assert lat["frame_ms"] == pytest.approx(1000 / 60)
    if lat["added_ms"]["n"]:
        # a note cannot come out before the look-ahead has passed since it was sent
        assert 0.0 <= lat["min_ms"] <= lat["added_ms"]["max"] < 1000.0
        assert math.isfinite(lat["before_frame_ms"]["median"])
    goals = doc["goals"]
    assert set(goals) >= {"scheduling_met", "cpu_met", "latency_within_one_frame_met"}
