"""Timelines: pieces and extremes sample the same in the scalar and the
vectorised path; a later part supersedes an earlier part's tail."""
from __future__ import annotations

import numpy as np

from live.motion.speed_profiles import profiles
from live.motion.timeline import Extremes, Pieces, Timeline, make_pieces
from tests.support.motion_support import planned


def pieces(seed=0, n=6, start=0.0):
    rng = np.random.default_rng(seed)
    t0 = start + np.cumsum(rng.uniform(0.1, 0.6, n))
    t1 = t0 + rng.uniform(0.05, 0.4, n)
    prof = profiles(rng.integers(0, 2, n), rng.integers(0, 3, n), 0.1, 0.6)
    return make_pieces(t0, t1, rng.normal(size=(n, 4, 3)), prof, np.zeros(3))


def test_scalar_and_vectorised_sampling_agree():
    p = pieces()
    ts = np.linspace(-1.0, 6.0, 3001)
    many = p.sample(ts)
    one = np.array([p.sample_one(float(t)) for t in ts])
    assert np.abs(many - one).max() < 1e-12
    e = Extremes(np.array([0.0, 1.0, 1.0, 2.5]), np.array([0.0, 1.0, 1.0, -0.5]))
    assert np.abs(e.sample(ts) - np.array([e.sample_one(float(t)) for t in ts])).max() < 1e-12


def test_pieces_hold_before_between_and_after():
    p = pieces()
    assert np.allclose(p.sample(np.array([-5.0]))[0], p.ctrl[0, 0])
    gap = p.t0[1] + p.dur[1] + 1e-3
    if gap < p.t0[2]:
        assert np.allclose(p.sample(np.array([gap]))[0], p.ctrl[1, 3])
    assert np.allclose(p.sample(np.array([99.0]))[0], p.ctrl[-1, 3])


def test_arc_length_parametrisation_follows_the_speed_profile():
    ctrl = np.array([[[0, 0, 0], [0.1, 0.3, 0], [0.5, 0.3, 0], [0.6, 0, 0]]], dtype=float)
    p = make_pieces([0.0], [1.0], ctrl, profiles([0], [0], 0.1, 0.6), np.zeros(3))
    ts = np.linspace(0, 1, 2001)
    step = np.linalg.norm(np.diff(p.sample(ts), axis=0), axis=1)
    assert step.std() / step.mean() < 0.02                   # constant speed along the curve


def test_extremes_ease_with_zero_velocity_at_each_extreme():
    e = Extremes(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]))
    h = 1e-6
    for t in (0.0, 1.0, 2.0):
        assert abs(e.sample_one(t + h) - e.sample_one(t)) < 1e-9


def test_timeline_hands_over_to_the_part_that_started_last():
    early, late = pieces(1), pieces(2, start=1.5)
    tl = Timeline((early,)).appended(late)
    ts = np.linspace(0.0, 5.0, 501)
    got = tl.sample(ts)
    before = ts < late.start
    assert np.allclose(got[before], early.sample(ts[before]))
    assert np.allclose(got[~before], late.sample(ts[~before]))
    assert np.allclose([tl.sample_one(float(t)) for t in ts], got)


def _part_by_part(line: Timeline, ts: np.ndarray) -> np.ndarray:
    """Each time through the part that rules it, sampled alone."""
    which = np.maximum(np.searchsorted(np.asarray(line.starts), ts, side="right") - 1, 0)
    out = np.empty(ts.shape + line.parts[0].sample(ts[:1]).shape[1:])
    for k in np.unique(which):
        out[which == k] = line.parts[k].sample(ts[which == k])
    return out


def test_a_timeline_samples_all_its_parts_at_once_as_each_alone():
    # a first part with no pieces (a live plan's ready pose), parts that
    # overlap, a one-piece part; times before, between and after
    ready = Pieces(np.zeros(0), np.zeros(0), np.zeros((0, 4, 3)), np.zeros((0, 4)), np.full(3, 0.25))
    one = pieces(3)
    line = Timeline((ready, pieces(1))).appended(pieces(2, start=1.5)).appended(
        Pieces(np.array([3.0]), np.array([0.5]), one.ctrl[:1], one.prof[:1], np.zeros(3))
    ).appended(pieces(4, start=4.2))
    ts = np.concatenate([np.linspace(-1.0, 9.0, 4001), np.random.default_rng(5).uniform(-2, 10, 999)])
    assert np.array_equal(line.sample(ts), _part_by_part(line, ts))
    assert np.array_equal(line.sample(ts.reshape(-1, 5)), line.sample(ts).reshape(-1, 5, 3))
    nods = Timeline((Extremes(np.array([0.0, 1.0]), np.array([0.0, 1.0])),)).appended(
        Extremes(np.array([0.5, 0.9, 2.0]), np.array([0.2, -0.4, 0.1]))).appended(
        Extremes(np.array([2.5]), np.array([0.3])))
    assert np.array_equal(nods.sample(ts), _part_by_part(nods, ts))


def test_a_real_plans_timelines_sample_at_once_as_part_by_part():
    plan = planned("drums").plan
    ts = np.arange(-0.5, plan.plans[-1].end_s + 1.0, 1 / 60)
    for name in ("right", "left", "nod", "sway"):
        line = getattr(plan, name)
        assert len(line.parts) > 50
        assert np.array_equal(line.sample(ts), _part_by_part(line, ts)), name
