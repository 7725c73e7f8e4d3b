"""On real pieces and every rig: dynamics shape the gesture, the
body keeps moving while the band plays, a left hand that takes part."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.motion_support import RIGS, config, planned, song

FPS = 240.0


def _revoiced(notes, velocity):
    """The piece with each pitched note's velocity set by ``velocity(k, n)``."""
    return tuple(n if n.is_rest else dataclasses.replace(
        n, intensity=int(min(120, max(1, round(velocity(k, n)))))) for k, n in enumerate(notes))


def _plan(notes, rig="adult", **overrides):
    segs = segment_notes(notes, SegmentParams.from_config(config()).for_notes(notes))
    params = MotionParams.from_config(config()).with_overrides(**overrides)
    return plan_song(segs, load_rig(rig), params), segs


def _path_per_s(plan, notes):
    t = np.arange(notes[0].onset_s, notes[-1].end_s, 1.0 / FPS)
    p = plan.world_right(t)
    return np.linalg.norm(np.diff(p, axis=0), axis=-1).sum() / (t[-1] - t[0])


def _widths(plan):
    return np.array([np.ptp(plan.world_right(np.linspace(sp.start_s, sp.end_s, 60))[:, 0])
                     for sp in plan.plans])


@pytest.mark.parametrize("piece", ["demo", "folk"])
@pytest.mark.parametrize("rig", RIGS)
def test_ff_against_pp_is_broader_and_travels_further(piece, rig):
    notes = song(piece)[0].notes
    pp, _ = _plan(_revoiced(notes, lambda k, n: 35), rig)
    ff, _ = _plan(_revoiced(notes, lambda k, n: 112), rig)
    path = _path_per_s(ff, notes) / _path_per_s(pp, notes)
    width = np.median(_widths(ff)) / np.median(_widths(pp))
    assert path >= 1.6, path
    assert width >= 1.3, width
    # and with dynamics off the loudness hardly shows
    pp0, _ = _plan(_revoiced(notes, lambda k, n: 35), rig, dynamics=0.0)
    ff0, _ = _plan(_revoiced(notes, lambda k, n: 112), rig, dynamics=0.0)
    assert np.median(_widths(ff0)) / np.median(_widths(pp0)) < 1.2


def test_a_fast_piece_at_ff_is_no_smaller_than_at_pp():
    """The reel: the speed limits win at ff, but loud never reads smaller."""
    notes = song("reel")[0].notes
    pp, _ = _plan(_revoiced(notes, lambda k, n: 35))
    ff, _ = _plan(_revoiced(notes, lambda k, n: 112))
    assert np.median(_widths(ff)) >= 1.1 * np.median(_widths(pp))
    assert _path_per_s(ff, notes) >= _path_per_s(pp, notes)


@pytest.mark.parametrize("piece", ["demo", "folk"])
def test_a_crescendo_grows_and_never_jumps(piece):
    notes = song(piece)[0].notes
    count = len(notes)
    plan, _ = _plan(_revoiced(notes, lambda k, n: 30 + 90 * k / count))
    widths = _widths(plan)
    third = len(widths) // 3
    assert widths[-third:].mean() >= 1.25 * widths[:third].mean()
    levels = np.array([sp.level for sp in plan.plans])
    assert levels[-1] > levels[0] + 0.5
    # sizes change smoothly: the level moves by little per segment
    assert np.abs(np.diff(levels)).max() < 0.15, np.abs(np.diff(levels)).max()


def test_the_band_keeps_the_body_moving_while_any_part_plays():
    """The band file's melody (ch 2) rests from 17.8 s to 172.8 s and from
    237 s: other parts lead there, so the body keeps moving while any channel
    plays (it stood still for 146 s)."""
    P = planned("drums")
    assert P.song.followed, "no other part led while the melody rested"
    led = sum(min(f.end_s, 172.8) - max(f.start_s, 17.8) for f in P.song.followed
              if f.end_s > 17.8 and f.start_s < 172.8)
    assert led >= 0.9 * (172.8 - 17.8), led
    # from 20 s: before it the melody's notes never meet the drums (no beats
    # at all; beats from the metre are left to docs/MOTION.md "Left alone")
    t = np.arange(20.0, 292.0, 1.0 / 60.0)
    targets = P.plan.sample_many(t)
    parts = {"right": targets.right_wrist, "left": targets.left_wrist,
             "head": targets.head, "torso": targets.torso}
    # the right hand never stands still for 2 s; head and torso follow the
    # beats the melody (or the part leading) shares with the drums, which
    # leave up to ~5 s without one (146 s still before)
    limits = {"right": 2.0, "left": 6.0, "head": 6.0, "torso": 6.0}
    for name, x in parts.items():
        moving = np.linalg.norm(np.diff(x, axis=0), axis=-1) > 1e-5
        still = longest = 0
        for m in moving:
            still = 0 if m else still + 1
            longest = max(longest, still)
        assert longest <= limits[name] * 60, (name, longest / 60.0)
        assert moving.mean() > 0.4, (name, moving.mean())


def test_a_long_rest_holds_the_hand_instead_of_drifting():
    """The folk tune with a 4 s rest put in after its 40th note (the notes
    after it 4 s later): the hand holds in x and breathes. (4 s is no silence
    of every part for the low rest, planner.LONG_REST_S: a melody rest up to
    midi.follow_gap_s, 4 s, is left a rest even while the band plays on.)"""
    notes = list(song("folk")[0].notes)
    k = next(i for i in range(40, len(notes)) if not notes[i].is_rest)
    before = notes[k]
    rest = dataclasses.replace(before, onset_s=before.end_s, pitch=None, intensity=0,
                               is_beat=False, is_rest=True,
                               duration=4.0 / before.sixteenth_s)
    later = [dataclasses.replace(n, onset_s=n.onset_s + 4.0 + before.duration_s)
             for n in notes[k + 1:]]
    revised = tuple(notes[:k + 1] + [rest] + later)
    plan, _ = _plan(revised)
    t = np.linspace(rest.onset_s + 0.2, rest.end_s - 1.0, 200)
    x = plan.world_right(t)
    assert np.abs(x[:, 0] - x[0, 0]).max() < 0.01          # holds in x ...
    assert np.ptp(x[:, 1]) > 0.003                         # ... and breathes
    # without the hold it would drift across the sweep for the rest's length
    assert np.linalg.norm(plan.world_right(np.array([rest.end_s + 0.3]))[0] - x[0]) > 0.02


def _left_share(plan, notes):
    t = np.arange(notes[0].onset_s, notes[-1].end_s, 1.0 / 60.0)
    home = plan.left.sample(np.array([-100.0]))[0]
    return float((np.linalg.norm(plan.left.sample(t) - home, axis=-1) > 0.01).mean())


@pytest.mark.parametrize("piece", ["demo", "folk", "reel"])
def test_the_left_hand_takes_part_for_a_share_of_the_time(piece):
    P = planned(piece)
    share = _left_share(P.plan, P.song.notes)
    assert 0.15 <= share <= 0.6, share


def test_the_left_hand_joins_loud_climaxes_and_rests_when_soft():
    notes = song("folk")[0].notes
    count = len(notes)
    cresc, _ = _plan(_revoiced(notes, lambda k, n: 30 + 90 * k / count))
    soft, _ = _plan(_revoiced(notes, lambda k, n: 30))
    t = np.arange(notes[0].onset_s, notes[-1].end_s, 1.0 / 60.0)
    half = len(t) // 2
    home = cresc.left.sample(np.array([-100.0]))[0]
    away = np.linalg.norm(cresc.left.sample(t) - home, axis=-1) > 0.01
    assert away[half:].mean() > 1.5 * away[:half].mean()
    assert _left_share(soft, notes) < _left_share(cresc, notes)
    # joined, it stays on its own side of the body: the hands never meet
    r, lw = cresc.world_right(t), cresc.left.sample(t)
    assert np.linalg.norm(r - lw, axis=-1).min() > 0.1
