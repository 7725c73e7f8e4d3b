"""The live performer's motion against the offline plan, without JACK: the
same file fed message by message on a simulated clock (a look-ahead longer
than the piece, so nothing is forced) must give the offline motion, also when
the arrival times jitter by milliseconds as real input does. Two faults it
found: a from-rest segment planned only a margin before its first note, its
lead-in cut from an ease to 50 ms (the gesture shrank for the speed limits),
and an acceleration check whose spikes depended on where its samples fell
(a millisecond of timing changed a gesture's size twofold)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.midi.song import DEMO_FILE, load_song
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.runtime.band import PerformerSetup, build_performers
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.demo_piece import BPM, PIECE_S, first_bars

RIG = load_rig("adult")


@pytest.fixture(scope="module")
def piece(tmp_path_factory):
    path = first_bars(tmp_path_factory.mktemp("bars"))
    config = load_config()
    song = load_song(path, melody=1, rhythm=2, config=config)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    config["segment"]["rho_ref"] = params.rho_ref
    offline = plan_song(segment_notes(song.notes, params), RIG, MotionParams.from_config(config))
    return path, song, config, offline


@pytest.mark.parametrize("jitter_s", [0.0, 0.002, 0.01])
def test_the_live_performer_plays_the_offline_motion(piece, jitter_s):
    path, song, config, offline = piece
    perf = build_performers(config, PerformerSetup(melody=1, rhythm=2), None, PIECE_S + 2.0, BPM)[0]
    rng = np.random.default_rng(7)
    start = 100.0                                   # the daemon's clock is not the file's
    for t, message in schedule(read_midi(path)):
        now = start + t + rng.uniform(0.0, jitter_s)
        perf.feed(now, message)
        perf.advance(now)
    perf.finish(now + 1.0)
    times = np.arange(0.5, song.notes[-1].onset_s, 1.0 / 60.0)
    d = np.linalg.norm(offline.world_right(times) - perf.plan.world_right(times + start), axis=1)
    assert np.percentile(d, 99) < 0.003 + jitter_s and d.max() < 0.02, (np.percentile(d, 99), d.max())


def test_a_millisecond_of_timing_does_not_change_a_gestures_size():
    config = load_config()
    song = load_song(DEMO_FILE, config=config)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    motion = MotionParams.from_config(config)
    segments = segment_notes(song.notes, params)

    def nudged(seg, k):
        return replace(seg, notes=tuple(replace(n, onset_s=n.onset_s + 0.001 * np.sin(3.0 * (k + i)))
                                        for i, n in enumerate(seg.notes)))
    plain = plan_song(segments, RIG, motion)
    moved = plan_song([nudged(s, k) for k, s in enumerate(segments)], RIG, motion)
    sizes = np.array([[p.y_factor, q.y_factor] for p, q in zip(plain.plans, moved.plans, strict=True)])
    assert np.abs(sizes[:, 0] - sizes[:, 1]).max() < 0.05, sizes
