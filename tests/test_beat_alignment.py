"""The Beat Alignment Score (live/render/beat_alignment.py): synthetic motion
whose speed minima sit on the beats or off them, and real renders."""
from __future__ import annotations

import json

import numpy as np
import pytest

from live.cli import main
from live.render.beat_alignment import alignment, beat_alignment, kinematic_beats
from live.render.offline import frame_times, render_plan
from tests.support.motion_support import planned

FPS = 60.0
PERIOD_S = 0.5


def pulsing(shift_s: float, fps: float = FPS, seconds: float = 20.0) -> np.ndarray:
    """Three joints whose speed 1 - cos(2 pi (t - shift) / T) falls to zero
    every T: (frames, 3, 3) positions, one of them still (as a foot is)."""
    t = np.arange(0.0, seconds, 1.0 / fps)
    phase = 2 * np.pi * (t - shift_s) / PERIOD_S
    x = (t - shift_s) - np.sin(phase) * PERIOD_S / (2 * np.pi)
    moving = np.stack([x, 0.3 * x, np.zeros_like(x)], axis=-1)
    return np.stack([moving, 0.5 * moving, np.zeros_like(moving)], axis=1)


BEATS = np.arange(1.0, 19.0, PERIOD_S)


@pytest.mark.parametrize("fps", [60.0, 240.0])
def test_minima_on_the_beats_score_near_one(fps):
    result = beat_alignment(pulsing(0.0, fps), fps, BEATS)
    assert result.score > 0.95
    assert result.precision > 0.85             # the minima before and after the beats count too
    assert result.music_beats == len(BEATS)
    assert abs(result.kinematic_beats - len(BEATS)) <= 4     # and the clip's two ends


@pytest.mark.parametrize("shift_frames, most", [(6, 0.2), (10, 0.02), (15, 1e-4)])
def test_minima_off_the_beats_score_low(shift_frames, most):
    shifted = beat_alignment(pulsing(shift_frames / FPS), FPS, BEATS)
    assert shifted.score < most
    # the kernel: 3 frames off is exp(-1/2)
    assert alignment(np.array([1.0]), np.array([1.0 + 3 / FPS]), 3 / FPS) == pytest.approx(
        np.exp(-0.5))


def test_kinematic_beats_are_where_the_smoothed_speed_is_least():
    minima = kinematic_beats(pulsing(0.0), FPS)
    inner = minima[(minima > 0.5) & (minima < 19.5)]
    assert np.abs((inner / PERIOD_S) - np.round(inner / PERIOD_S)).max() * PERIOD_S <= 1.0 / FPS


def test_nothing_to_score():
    still = np.zeros((100, 3, 3))
    assert beat_alignment(still, FPS, []).score is None
    assert beat_alignment(still, FPS, [0.5]).score == 0.0      # music beats, no kinematic ones


def test_the_demo_stays_on_its_beats():
    """The demo renders at 0.43 (Bailando's form; docs/MOTION.md "Still on
    the beat"): it must not drop below 0.4."""
    P = planned("demo")
    rendered = render_plan(P.plan, P.rig, frame_times(P.song.duration_s, FPS))
    beats = [n.onset_s for n in P.song.notes if n.is_beat]
    result = beat_alignment(rendered.positions, FPS, beats)
    assert result.score >= 0.4, result
    # against beats 0.2 s early or late the same motion scores far lower
    # (measured 0.15 and 0.07): the score sees the ictus
    for shift in (-0.2, 0.2):
        assert beat_alignment(rendered.positions, FPS, np.array(beats) + shift).score < 0.25


def test_render_json_reports_the_score(tmp_path, capsys):
    out = tmp_path / "funk.json"
    path = "tests/data/midi/permissive/drumkit_on_channel1_funk_kit_tonejs.mid"
    assert main(["render", path, "-o", str(tmp_path / "funk.bvh"), "--json", str(out)]) == 0
    assert "beat alignment" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["beats"] == {"rhythm": 0, "metre": sum(n["is_beat"] for n in doc["notes"])}
    assert 0.0 <= doc["beat_alignment"]["score"] <= 1.0
    assert doc["beat_alignment"]["music_beats"] == doc["beats"]["metre"] > 0
