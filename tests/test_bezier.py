"""Cubic Bezier maths: points, derivatives, arc-length tables, 1-D inversion."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from live.motion import bezier


def random_ctrl(seed: int, n: int = 5) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(n, 4, 3))


def test_point_passes_through_the_ends_and_weights_sum_to_one():
    ctrl = random_ctrl(1)
    assert np.allclose(bezier.point(ctrl, np.zeros(5)), ctrl[:, 0])
    assert np.allclose(bezier.point(ctrl, np.ones(5)), ctrl[:, 3])
    assert np.allclose(bezier.bernstein(np.linspace(0, 1, 11)).sum(-1), 1.0)


def test_derivative_matches_finite_differences_and_end_tangents():
    ctrl = random_ctrl(2)
    u = np.full(5, 0.37)
    h = 1e-6
    numeric = (bezier.point(ctrl, u + h) - bezier.point(ctrl, u - h)) / (2 * h)
    assert np.allclose(bezier.derivative(ctrl, u), numeric, atol=1e-6)
    # end speed is 3 |P3 - P2| per unit parameter: the fact docs/DESIGN.md §4.3's L1 cap rests on
    assert np.allclose(bezier.derivative(ctrl, np.ones(5)), 3 * (ctrl[:, 3] - ctrl[:, 2]))


def test_arc_table_is_normalised_and_increasing_and_survives_zero_length():
    ctrl = np.concatenate([random_ctrl(3), np.ones((1, 4, 3))])
    table, length = bezier.arc_table(ctrl)
    assert np.allclose(table[:, 0], 0) and np.allclose(table[:, -1], 1)
    assert np.all(np.diff(table, axis=1) > 0)
    assert length[-1] == 0
    straight = np.array([[[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]], dtype=float)
    table, length = bezier.arc_table(straight)
    assert np.isclose(length[0], 3.0) and np.allclose(table[0], np.linspace(0, 1, 33))


@settings(max_examples=60, deadline=None)
@given(st.floats(0.05, 0.66), st.floats(0.67, 0.98), st.floats(0.0, 1.0))
def test_invert_cubic_1d_is_exact(c1, c2, x):
    v = bezier.invert_cubic_1d(np.array(c1), np.array(c2), np.array(x))
    assert abs(bezier.cubic_1d(c1, c2, v) - x) < 1e-10


def test_unit_has_a_fallback_for_zero_vectors():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]])
    out = bezier.unit(v, fallback=np.array([0.0, 1.0, 0.0]))
    assert np.allclose(out, [[0.6, 0.8, 0.0], [0.0, 1.0, 0.0]])
