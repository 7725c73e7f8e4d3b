"""The planner's fits and fast paths give their plain forms' answers (docs/MOTION.md
"Speed"): the reach fit's bisection in one kernel, the chain kernel, the
uniform Bezier samples, the vector lengths and the profile inversion; on the
real chains of the demo and the reel on every rig."""
from __future__ import annotations

import numpy as np
import pytest

from live.motion import bezier, fits
from live.motion.keyframes import Kind
from live.motion.planner import MIN_FACTOR
from live.motion.reach import (
    CHECK_BASIS,
    CHECK_SAMPLES,
    FIT_STEPS,
    MARGIN,
    body_frame,
    curve_in_reach,
    fit_factor,
    scale_y,
)
from live.motion.trajectory import Leave, Shape, ShapeParams, chain_controls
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
def test_the_reach_kernel_bisects_as_the_step_by_step_fit(piece, rig):
    """fits.reach_bisected (every try's chain rebuilt and checked in one
    kernel) gives fit_factor over chain_controls and curve_in_reach, with and
    without a lead-in, straight or continuing a leave."""
    sp_ = ShapeParams(0.12, 0.09, 0.4, 1.8)
    first = Leave(np.array([0.6, -0.8, 0.0]), np.array([0.01, 0.02, 0.0]))
    checked = 0
    for p, _, points, times, shapes, intensity in _chains(piece, rig):
        frame = body_frame(p.rig, p.params)
        dirs = np.where(np.arange(len(points)) % 2, 1.0, -1.0)
        # push the heights out so that some chains leave reach
        wide = points.copy()
        wide[1:, 1] = frame.y_mid + 2.5 * (points[1:, 1] - frame.y_mid)
        for leave, skip in ((Leave.straight(), False), (first, False), (first, True)):
            q = wide.copy()
            if skip:
                q[1] = q[0]

            def inside(f, q=q, leave=leave, skip=skip, chain_of=(times, shapes, intensity, dirs),
                       frame=frame):
                chain = scale_y(q, frame.y_mid, f, fixed=np.arange(len(q)) == 0)
                if skip:
                    chain[1] = q[0]
                    chain = chain[1:]
                n = len(chain)
                ctrl, _ = chain_controls(chain, *(a[-n:] for a in chain_of), leave, sp_)
                return curve_in_reach(ctrl, frame.shoulder, frame.radius)
            want = fit_factor(inside, lo=MIN_FACTOR)
            if want == 1.0:
                continue
            n = len(q) - int(skip)
            got = fits.reach_bisected(q, frame.y_mid, skip, times[-n:], shapes[-n:],
                                      intensity[-n:], dirs[-n:], leave.tangent, leave.offset,
                                      sp_.l1, sp_.l2, sp_.bounce, sp_.v_max, CHECK_BASIS,
                                      frame.shoulder, frame.radius, MARGIN, MIN_FACTOR,
                                      FIT_STEPS)
            assert got == want
            checked += 1
    assert checked >= 5


def test_the_chain_kernel_is_the_vectorised_chain():
    """fits.chain_into (through chain_controls) gives the controls of the
    chain's definition (live/motion/trajectory.py) written over arrays."""
    p = planned("reel", "adult")
    sp_ = ShapeParams(0.12, 0.09, 0.4, 1.8)
    first = Leave(np.array([0.6, -0.8, 0.0]), np.array([0.01, 0.02, 0.0]))
    for _, _, q, times, shapes, intensity in _chains("reel", "adult"):
        dirs = np.where(np.arange(len(q)) % 2, 1.0, -1.0)
        got, leaves = chain_controls(q, times, shapes, intensity, dirs, first, sp_)
        chord = np.diff(q, axis=0)
        length = np.linalg.norm(chord, axis=-1)
        want = np.stack([q[:-1], q[:-1] + chord / 3.0, q[1:] - chord / 3.0, q[1:]], axis=1)
        want[0, 1] = q[0] + first.tangent * length[0] / 3.0 + first.offset
        for j in range(1, len(q) - 1):
            d = q[j + 1] - q[j - 1]
            tan = d / np.linalg.norm(d)
            if shapes[j] == Shape.BREAK:
                u = chord[j - 1] / length[j - 1]
                a = np.clip(intensity[j] / 120.0, 0.0, 1.0)
                l1 = min(sp_.l1, sp_.v_max * (times[j] - times[j - 1]) / 3.0)
                p2 = (1.0 - a) * (q[j] - u * l1) + a * (q[j] + np.array([0.0, sp_.l2, 0.0]))
                w = p2 - q[j]
                rebound = np.array([dirs[j] * abs(w[0]), w[1], w[2]]) * sp_.bounce
                want[j - 1, 2], want[j, 1] = p2, q[j] + rebound
                assert np.allclose(leaves[j - 1].offset, rebound, rtol=0, atol=1e-15)
            else:
                want[j - 1, 2] = q[j] - tan * length[j - 1] / 3.0
                want[j, 1] = q[j] + tan * length[j] / 3.0
                assert np.allclose(leaves[j - 1].tangent, tan, rtol=0, atol=1e-15)
        assert np.allclose(got, want, rtol=0, atol=1e-14)
    assert len(p.plan.plans) > 5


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
