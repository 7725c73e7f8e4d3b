"""``live-motion bench render`` on a short loop: the table and the JSON."""
from __future__ import annotations

import json

from live.bench.render import looped
from live.cli import main
from tests.support.motion_support import song


def test_looped_notes_fill_the_duration_in_order():
    s, _ = song("demo")
    notes, duration = looped(s.notes, 150.0)
    onsets = [n.onset_s for n in notes]
    assert duration == 150.0 and onsets == sorted(onsets)
    assert onsets[-1] < 150.0 < onsets[-1] + 5 and len(notes) > 2 * len(s.notes)


def test_bench_render_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "render", "--minutes", "0.25", "--frames", "300", "--repeats", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "x real time" in text and "p99" in text and "beat alignment" in text
    doc = json.loads(out.read_text())
    assert doc["frames"] == 900 and doc["offline_x_realtime"] > 0
    assert doc["live_frame_ms"]["p99"] > 0 and doc["live_sample_ms"]["median"] > 0
    assert 0.0 < doc["beat_alignment"]["score"] <= 1.0 and doc["beat_alignment"]["music_beats"] > 0
    assert 0 < doc["live_frame_cpu_ms"]["median"] <= doc["live_frame_cpu_ms"]["p99"]
    # each frame's own cost (its fastest of a few solves), for every live frame
    own = doc["live_frame_own_ms"]
    assert own["n"] == 300 and 0 < own["median"] <= own["p99"] <= own["max"]
    assert "fastest of" in text
