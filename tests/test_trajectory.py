"""Control points of Figures 5 and 6: C1 at regular notes, the V at beats."""
from __future__ import annotations

import numpy as np

from live.motion import bezier
from live.motion.trajectory import (
    Leave,
    Shape,
    ShapeParams,
    chain_controls,
    l1_capped,
    shrink_toward_chords,
    turn_angle,
)

SP = ShapeParams(l1=0.1, l2=0.08, bounce=0.5, v_max=2.0)


def chain(shape, intensity=90.0, dt=0.5):
    points = np.array([[0.0, 1.2, 0.3], [0.2, 1.1, 0.3], [0.4, 1.25, 0.3]])
    times = np.array([0.0, dt, 2 * dt])
    return chain_controls(points, times, np.array([0, shape, 0]),
                          np.array([0.0, intensity, 0.0]), np.ones(3), Leave.straight(), SP)


def test_regular_joint_is_c1_with_thirds_of_the_chords():
    ctrl, leaves = chain(Shape.SMOOTH)
    assert turn_angle(ctrl)[0] < 1e-6          # arccos resolves ~1e-8 near 0
    p0 = ctrl[0, 3]
    assert np.isclose(np.linalg.norm(ctrl[0, 2] - p0), np.linalg.norm(ctrl[0, 3] - ctrl[0, 0]) / 3)
    assert np.isclose(np.linalg.norm(ctrl[1, 1] - p0), np.linalg.norm(ctrl[1, 3] - ctrl[1, 0]) / 3)
    tangent = bezier.unit(np.array([0.4, 0.05, 0.0]))
    assert np.allclose(bezier.unit(ctrl[1, 1] - p0), tangent)
    assert np.allclose(leaves[0].tangent, tangent)


def test_beat_joint_is_figure_6s_v():
    ctrl, leaves = chain(Shape.BREAK, intensity=60.0)
    p0 = ctrl[0, 3]
    u = bezier.unit(p0 - ctrl[0, 0])
    a = 60.0 / 120.0
    g1, g2 = p0 - SP.l1 * u, p0 + SP.l2 * np.array([0.0, 1.0, 0.0])
    assert np.allclose(ctrl[0, 2], (1 - a) * g1 + a * g2)
    w = ctrl[0, 2] - p0
    mirrored = np.array([abs(w[0]), w[1], w[2]])           # onward (+x) and up
    assert np.allclose(ctrl[1, 1], p0 + SP.bounce * mirrored)
    assert np.allclose(leaves[0].offset, SP.bounce * mirrored)
    assert turn_angle(ctrl)[0] > 0.5


def test_louder_beats_fall_more_steeply():
    soft, _ = chain(Shape.BREAK, intensity=20.0)
    loud, _ = chain(Shape.BREAK, intensity=120.0)

    def drop(c):
        return (c[0, 2] - c[0, 3])[1]

    assert drop(loud) > drop(soft)
    assert np.allclose(loud[0, 2], loud[0, 3] + SP.l2 * np.array([0, 1, 0]))   # a = 1: from above


def test_l1_is_capped_by_the_speed_limit():
    assert np.allclose(l1_capped(1.0, 2.0, np.array([0.06, 3.0])), [0.04, 1.0])
    big = ShapeParams(l1=5.0, l2=0.0, bounce=0.0, v_max=2.0)
    points = np.array([[0.0, 1.0, 0.3], [0.3, 1.0, 0.3], [0.5, 1.0, 0.3]])
    ctrl, _ = chain_controls(points, np.array([0.0, 0.09, 0.5]), np.array([0, 1, 0]),
                             np.zeros(3), np.ones(3), Leave.straight(), big)
    # intensity 0: P2 = G1, at L1 = v_max * T / 3 from P0, so the arrival speed bound holds
    assert np.isclose(np.linalg.norm(ctrl[0, 3] - ctrl[0, 2]), 2.0 * 0.09 / 3)
    assert 3 * np.linalg.norm(ctrl[0, 3] - ctrl[0, 2]) / 0.09 <= 2.0 + 1e-12


def test_the_first_point_continues_what_the_previous_segment_started():
    points = np.array([[0.0, 1.2, 0.3], [0.2, 1.1, 0.3]])
    tangent = np.array([0.0, 1.0, 0.0])
    ctrl, _ = chain_controls(points, np.array([0.0, 1.0]), np.zeros(2, int), np.zeros(2),
                             np.ones(2), Leave(tangent, np.zeros(3)), SP)
    chord = np.linalg.norm(points[1] - points[0])
    assert np.allclose(ctrl[0, 1], points[0] + tangent * chord / 3)
    offset = np.array([0.01, 0.02, 0.0])
    ctrl, _ = chain_controls(points, np.array([0.0, 1.0]), np.zeros(2, int), np.zeros(2),
                             np.ones(2), Leave(np.zeros(3), offset), SP)
    assert np.allclose(ctrl[0, 1], points[0] + offset)


def test_shrinking_toward_chords_straightens_only_the_masked_pieces():
    ctrl, _ = chain(Shape.BREAK)
    out = shrink_toward_chords(ctrl, np.array([True, False]), 0.0)
    assert np.allclose(out[0, 1], out[0, 0]) and np.allclose(out[0, 2], out[0, 3])
    assert np.allclose(out[1], ctrl[1])
