"""Keyframes (eq. 7-8 as docs/DESIGN.md §4.2 reads them) and the Figure 8 y-rescale."""
from __future__ import annotations

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.midi.notes import Note
from live.motion.keyframes import Kind, plan_keyframes
from live.motion.params import MotionParams
from live.motion.reach import body_frame, reach_ratio

S16 = 0.125


def melody(pitches, durations=None, beats=(), start=10.0):
    durations = durations or [2] * len(pitches)
    notes, t = [], start
    for k, (p, d) in enumerate(zip(pitches, durations, strict=True)):
        notes.append(Note(t, p, d, 0 if p is None else 90, k in beats, p is None, S16))
        t += d * S16
    return tuple(notes)


@pytest.fixture(scope="module")
def frame():
    return body_frame(load_rig("adult"), MotionParams())


def test_x_runs_with_time_across_the_sweep_in_either_direction(frame):
    notes = melody([60, 62, 64, 65], [2, 2, 4, 8])
    end = notes[-1].end_s
    for direction in (1, -1):
        kf = plan_keyframes(notes, notes[0].onset_s, end, direction, frame, 0.03, 0.03)
        share = (kf.times - notes[0].onset_s) / (end - notes[0].onset_s)
        want = frame.sweep_start(direction) + direction * share * frame.x_scale
        assert np.allclose(kf.points[:, 0], want)
        assert np.isclose(kf.end_point[0], frame.sweep_start(direction) + direction * frame.x_scale)
        assert np.allclose(kf.points[:, 2], frame.depth_at(kf.points[:, 0]))   # the working surface


def test_median_pitch_sits_at_mid_height_and_height_follows_pitch(frame):
    notes = melody([60, 67, 64, 72, 64])
    kf = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.03)
    y = kf.points[:, 1]
    assert np.allclose(y[[2, 4]], frame.y_mid)                 # the median, 64
    assert np.allclose(np.diff(y[[0, 2, 1, 3]]) > 0, True)
    assert np.isclose(y[1] - y[2], 3 * 0.03 * frame.arm)       # eq. 8: semitones x y_scale


def test_rests_keep_the_previous_height_with_a_dip(frame):
    notes = melody([60, None, 64, None, None])
    kf = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.05)
    y = kf.points[:, 1]
    dip = 0.05 * frame.arm
    assert np.isclose(y[1], y[0] - dip) and np.isclose(y[3], y[2] - dip) and np.isclose(y[4], y[2] - dip)
    assert list(kf.kinds) == [Kind.REGULAR, Kind.REST, Kind.REGULAR, Kind.REST, Kind.REST]


def test_out_of_reach_keyframes_rescale_y_instead_of_clipping(frame):
    notes = melody([40, 90, 60, 65, 70])                       # a 50-semitone leap
    kf = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.03)
    assert kf.y_factor < 1.0
    pts = np.vstack([kf.points, kf.end_point])
    assert reach_ratio(pts, frame.shoulder, frame.radius).max() <= 1.0
    y = kf.points[:, 1]
    assert y[1] > y[4] > y[3] > y[2] > y[0]                   # order kept: rescaled, not clipped
    raw = plan_keyframes(notes[2:], notes[2].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.03)
    assert raw.y_factor == 1.0


def test_a_segment_of_only_rests_stays_at_mid_height(frame):
    notes = melody([None, None])
    kf = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, -1, frame, 0.03, 0.0)
    assert np.allclose(kf.points[:, 1], frame.y_mid)
