"""The planner's fast paths give their plain forms' answers to the bit (docs/MOTION.md
"Speed"): the reach fit's bisection asked several steps at a time, many chains'
controls and reach answers at once, the uniform Bezier samples, the vector
lengths and the profile inversion; on the real chains of the demo and the reel
on every rig."""
from __future__ import annotations

import numpy as np
import pytest

from live.motion import bezier
from live.motion.keyframes import Kind
from live.motion.planner import MIN_FACTOR
from live.motion.reach import (
    CHECK_SAMPLES,
    FIT_STEPS,
    bisected,
    body_frame,
    curve_in_reach,
    curves_in_reach,
    fit_factor,
)
from live.motion.trajectory import Leave, Shape, ShapeParams, chain_controls, chains_controls
from tests.support.motion_support import RIGS, planned


def _chains(piece: str, rig: str):
    """Each segment's chain points (lead-in start, keyframes, sweep's end),
    times, shapes and intensities as the planner built them."""
    p = planned(piece, rig)
    for sp in p.plan.plans:
        ctrl = sp.chain
        points = np.vstack([ctrl[:, 0], ctrl[-1:, 3]])
        kf = sp.keyframes
        n = len(points)
        times = np.linspace(sp.start_s - 0.3, sp.end_s, n)
        shapes = np.zeros(n, dtype=int)
        shapes[n - len(kf) - 1:n - 1] = np.where(kf.kinds == Kind.REGULAR, Shape.SMOOTH, Shape.BREAK)
        intensity = np.zeros(n)
        intensity[n - len(kf) - 1:n - 1] = kf.intensity
        yield p, sp, points, times, shapes, intensity


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("piece", ["demo", "reel"])
def test_many_chains_at_once_are_each_chain_to_the_bit(piece, rig):
    sp_ = ShapeParams(0.12, 0.09, 0.4, 1.8)
    first = Leave(np.array([0.6, -0.8, 0.0]), np.array([0.01, 0.02, 0.0]))
    checked = 0
    for p, _, points, times, shapes, intensity in _chains(piece, rig):
        frame = body_frame(p.rig, p.params)
        factors = [1.0, 0.9, 0.5, 0.05]
        batch = np.stack([points] * len(factors))
        for k, f in enumerate(factors):
            batch[k, 1:, 1] = frame.y_mid + f * (points[1:, 1] - frame.y_mid)
        dirs = np.where(np.arange(len(points)) % 2, 1.0, -1.0)
        for leave in (Leave.straight(), first):
            many = chains_controls(batch, times, shapes, intensity, dirs, leave, sp_)
            reach = curves_in_reach(many, frame.shoulder, frame.radius)
            for k in range(len(factors)):
                one, _ = chain_controls(batch[k], times, shapes, intensity, dirs, leave, sp_)
                assert np.array_equal(many[k], one)
                assert bool(reach[k]) == curve_in_reach(one, frame.shoulder, frame.radius)
                checked += 1
    assert checked > 20


@pytest.mark.parametrize("levels", [1, 2, 3, 4, 5])
def test_bisection_asked_in_rounds_is_the_step_by_step_one(levels):
    calls = []

    def answers_for(limit):
        def many(factors):
            calls.append(len(factors))
            return [f <= limit for f in factors]
        return many
    limits = np.concatenate([np.linspace(0.0, 0.999, 301), [MIN_FACTOR, 0.5, 0.75]])
    for limit in limits:
        want = fit_factor(lambda f, limit=limit: f <= limit, lo=MIN_FACTOR)
        assert bisected(answers_for(limit), lo=MIN_FACTOR, levels=levels) == want
    rounds = -(-FIT_STEPS // levels)
    assert len(calls) == rounds * len(limits)
    assert max(calls) == 2 ** min(levels, FIT_STEPS) - 1


@pytest.mark.parametrize("rig", RIGS)
def test_uniform_samples_and_lengths_equal_einsum_and_norm(rig):
    for _, sp, *_ in _chains("demo", rig):
        ctrl = sp.chain
        u = np.linspace(0.0, 1.0, CHECK_SAMPLES + 1)
        want = np.einsum("jk,...kd->...jd", bezier.bernstein(u), ctrl)
        got = bezier.sample_uniform(ctrl, CHECK_SAMPLES)
        assert np.array_equal(got, want)
        assert np.array_equal(bezier.lengths(got), np.linalg.norm(got, axis=-1))
        assert np.array_equal(bezier.lengths(got, keepdims=True),
                              np.linalg.norm(got, axis=-1, keepdims=True))
        table, total = bezier.arc_table(ctrl)
        assert np.all(np.diff(table, axis=-1) >= 0.0) and np.all(total > 0.0)


def test_profile_inversion_is_newton_on_the_plain_cubic():
    p = planned("reel", "adult")
    prof = np.concatenate([sp.right.prof for sp in p.plan.plans])
    x = np.linspace(-0.05, 1.05, 257)
    c1, c2 = prof[:, None, 0], prof[:, None, 2]
    v = np.clip(np.broadcast_to(x, c1.shape[:1] + x.shape), 0.0, 1.0)
    target = v
    for _ in range(bezier.NEWTON_STEPS):
        v = np.clip(v - (bezier.cubic_1d(c1, c2, v) - target) / bezier.cubic_1d_slope(c1, c2, v),
                    0.0, 1.0)
    got = bezier.invert_cubic_1d(c1, c2, x)
    assert np.array_equal(got, v)
    inside = (x > 0.0) & (x < 1.0)
    assert np.max(np.abs(bezier.cubic_1d(c1, c2, got) - x)[:, inside]) < 1e-12
