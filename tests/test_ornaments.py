"""live.motion.ornaments: grace notes and fast runs folded toward their main
note, on a constructed ornament over the demo's melody and on the band file's
real 42 ms runs; pitch order and every onset's time kept."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.motion.keyframes import plan_keyframes, raw_heights
from live.motion.ornaments import fold_heights, folded
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.motion.reach import body_frame
from tests.support.motion_support import config, song

GRACE_S = 0.06


def _order_kept(heights, notes) -> bool:
    p = [(h, n.pitch) for h, n in zip(heights, notes, strict=True) if n.pitch is not None]
    return all((ha > hb) == (pa > pb) for ha, pa in p for hb, pb in p if pa != pb)


def _ornamented():
    """A segment of the demo's melody with a grace note an octave above each
    of three non-beat main notes, 40 ms before it (an acciaccatura), and a
    three-note run into a fourth."""
    s, segs = song("demo")
    seg = max(segs, key=lambda g: len(g.notes))
    notes = list(seg.notes)
    mains = [k for k in range(2, len(notes) - 1) if notes[k].pitch is not None][:4]
    out, graces = [], []
    for k, n in enumerate(notes):
        if k in mains[:3]:
            graces.append(len(out))
            out.append(replace(n, onset_s=n.onset_s - 0.04, pitch=n.pitch + 12, duration=0.3,
                               is_beat=False))
        if k == mains[3]:
            for j, d in enumerate((-0.09, -0.06, -0.03)):
                graces.append(len(out))
                out.append(replace(n, onset_s=n.onset_s + d, pitch=n.pitch - 3 + j, duration=0.2,
                                   is_beat=False))
        out.append(n)
    return seg, tuple(out), graces


def test_a_constructed_ornament_is_folded_into_its_main_note():
    seg, notes, graces = _ornamented()
    fold, main = folded(notes, GRACE_S)
    assert list(np.flatnonzero(fold)) == graces            # the graces, nothing else
    assert all(main[g] == g + 1 for g in graces[:3])        # an acciaccatura's main follows it
    assert main[graces[3]] == main[graces[4]] == main[graces[5]] == graces[5] + 1   # the run's
    assert not fold[[0, len(notes) - 1]].any()
    rig = load_rig("adult")
    params = MotionParams.from_config(config())
    frame = body_frame(rig, params)
    raw = raw_heights(notes, frame, 0.03 * frame.arm, 0.03 * frame.arm)
    got = fold_heights(raw, notes, GRACE_S)
    assert _order_kept(raw, notes) and _order_kept(got, notes)
    pulled = [abs(got[g] - got[main[g]]) / abs(raw[g] - raw[main[g]]) for g in graces]
    assert all(p <= 1.0 + 1e-9 for p in pulled)            # never pushed away
    assert all(p < 0.3 for p in pulled[:3])                 # the octave leaps mostly folded
    assert pulled[-1] < 0.3 and min(pulled[3:5]) < 1.0      # the run, as far as order allows
    keep = ~fold
    assert np.array_equal(got[keep], raw[keep])             # only the graces move
    # the keyframes keep every onset's time, beats included
    kf = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.03, GRACE_S)
    assert np.array_equal(kf.times, [n.onset_s for n in notes])
    assert _order_kept(kf.points[:, 1], notes)
    plain = plan_keyframes(notes, notes[0].onset_s, notes[-1].end_s, 1, frame, 0.03, 0.03, 0.0)
    assert np.array_equal(plain.points[keep, 0], kf.points[keep, 0])


def test_nothing_folds_without_a_threshold_or_on_beats():
    _, notes, graces = _ornamented()
    assert not folded(notes, 0.0)[0].any()
    on_beat = tuple(replace(n, is_beat=True) if k in graces else n for k, n in enumerate(notes))
    assert not folded(on_beat, GRACE_S)[0].any()


@pytest.mark.parametrize("rig", ["adult", "child"])
def test_the_band_files_runs_fold_and_keep_pitch_order_and_time(rig):
    """The band file's melody has 42 ms runs (20 notes fold at 60 ms): in the
    planned motion each folded keyframe lies nearer its main note's height
    than without folding, pitch order and every keyframe time are kept."""
    s, segs = song("drums")
    base = MotionParams.from_config(config())
    assert base.grace_s == GRACE_S
    r = load_rig(rig)
    with_fold = plan_song(segs, r, base)
    without = plan_song(segs, r, replace(base, grace_s=0.0))
    total = 0
    for sp, sq, seg in zip(with_fold.plans, without.plans, segs, strict=True):
        assert np.array_equal(sp.keyframes.times, [n.onset_s for n in seg.notes])
        assert _order_kept(sp.keyframes.points[:, 1], seg.notes)
        fold, main = folded(seg.notes, base.grace_s)
        total += int(fold.sum())
        if fold.any():
            # heights relative to the segment's scale, so the two fits compare
            got, plain = (np.abs(kf.points[fold, 1] - kf.points[main[fold], 1]) / kf.y_factor
                          for kf in (sp.keyframes, sq.keyframes))
            assert (got < plain + 1e-9).all() and got.sum() < 0.8 * plain.sum()
    assert total >= 15
