"""The reach sphere, the working plane and ready poses on every rig, and a
property: random segments planned in a row never take a wrist out of reach."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from live.body.ik import solve_pose
from live.body.rig import forward_kinematics
from live.body.rigs import load_rig
from live.errors import ConfigError
from live.midi.notes import Note
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.motion.reach import body_frame, fit_factor, reach_ratio, scale_y
from live.segmentation.dp import make_segment
from live.segmentation.objective import SegmentParams

RIGS = {name: load_rig(name) for name in ("adult", "child", "tall")}


@pytest.mark.parametrize("name", list(RIGS))
def test_geometry_scales_with_the_arm(name):
    rig = RIGS[name]
    f = body_frame(rig, MotionParams())
    arm = rig.arm_length("right")
    assert f.arm == pytest.approx(arm)
    assert f.radius < arm * 0.92
    assert 0.5 * arm < f.x_scale < 1.5 * arm
    for p in (f.neutral_right, f.sweep_start(1) * np.array([1, 0, 0]) + [0, f.y_mid, f.plane_z],
              f.sweep_start(-1) * np.array([1, 0, 0]) + [0, f.y_mid, f.plane_z]):
        assert reach_ratio(p, f.shoulder, f.radius) < 1.0
    assert reach_ratio(f.home_left, f.shoulder_left, f.radius_left) < 1.0


def test_params_that_leave_no_room_are_refused():
    with pytest.raises(ConfigError, match="plane_depth"):
        body_frame(RIGS["adult"], MotionParams(plane_depth=0.8, reach_factor=0.6))


def test_scale_y_and_fit_factor():
    pts = np.array([[0.0, 2.0, 0.0], [0.0, 0.0, 0.0]])
    assert np.allclose(scale_y(pts, 1.0, 0.5)[:, 1], [1.5, 0.5])
    assert np.allclose(scale_y(pts, 1.0, 0.5, np.array([True, False]))[:, 1], [2.0, 0.5])
    assert fit_factor(lambda f: f <= 0.3) == pytest.approx(0.3, abs=1e-4)
    assert fit_factor(lambda f: True) == 1.0


@st.composite
def melodies(draw):
    n = draw(st.integers(2, 40))
    pitches = draw(st.lists(st.one_of(st.none(), st.integers(20, 110)), min_size=n, max_size=n))
    durs = draw(st.lists(st.sampled_from([0.25, 0.5, 1, 2, 3, 4, 8, 16]), min_size=n, max_size=n))
    beats = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    loud = draw(st.lists(st.integers(1, 120), min_size=n, max_size=n))
    sixteenth = draw(st.sampled_from([0.05, 0.1, 0.15]))
    cuts = sorted(set(draw(st.lists(st.integers(1, n - 1), max_size=6))))
    notes, t = [], 0.5
    for p, d, b, v in zip(pitches, durs, beats, loud, strict=True):
        notes.append(Note(t, p, float(d), 0 if p is None else v, b and p is not None, p is None,
                          sixteenth))
        t += d * sixteenth
    bounds = [0, *cuts, n]
    params = SegmentParams(rho_ref=0.1)
    return [make_segment(notes, a, b, params) for a, b in zip(bounds, bounds[1:], strict=False)]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(melodies(), st.sampled_from(list(RIGS)), st.sampled_from([None, "jazz", "e1", "country"]))
def test_random_music_never_takes_a_wrist_out_of_reach(segments, rig_name, preset):
    from live.config.loader import load_config
    rig = RIGS[rig_name]
    params = MotionParams.from_config(load_config(), preset)
    plan = plan_song(segments, rig, params)
    ts = np.arange(0.0, segments[-1].end_s + 1.5, 1 / 120)
    pose = solve_pose(rig, plan.sample_many(ts))
    pos = forward_kinematics(rig, pose).positions
    assert np.all(np.isfinite(pos))
    for side in ("r", "l"):
        d = np.linalg.norm(pos[:, rig.index(f"{side}_wrist")] - pos[:, rig.index(f"{side}_shoulder")],
                           axis=1)
        assert d.max() <= rig.arm_length("right") * params.reach_factor + 1e-9
    # rescaled, never clipped: within each segment higher pitches still sit higher
    for sp in plan.plans:
        notes = sp.keyframes
        pitched = [(segments[sp.index].notes[k].pitch, notes.points[k, 1])
                   for k in range(len(notes)) if segments[sp.index].notes[k].pitch is not None]
        for pa, ya in pitched:
            for pb, yb in pitched:
                if pa > pb:
                    assert ya > yb


def _frame_values(f) -> list:
    return [np.asarray(getattr(f, name), dtype=float).tolist()
            for name in f.__dataclass_fields__]


@pytest.mark.parametrize("name", list(RIGS))
def test_a_frame_is_made_once_per_rig_and_the_params_it_reads(name):
    """body_frame shares one read-only frame per rig and values of the params it
    reads; every other param leaves the frame as it is (so the key is whole)."""
    import dataclasses

    from live.motion.reach import _FRAME_PARAMS, _made_frame
    rig = RIGS[name]
    base = MotionParams()
    shared = body_frame(rig, base)
    assert body_frame(rig, MotionParams()) is shared
    assert _frame_values(shared) == _frame_values(_made_frame(rig, base))
    with pytest.raises(ValueError):
        shared.neutral_right[0] += 1.0            # shared: nobody may change it
    for field in dataclasses.fields(base):
        value = getattr(base, field.name)
        if not isinstance(value, float):
            continue
        other = dataclasses.replace(base, **{field.name: value * 0.97 + 0.001})
        made = _frame_values(_made_frame(rig, other))
        if field.name in _FRAME_PARAMS:
            assert body_frame(rig, other) is not shared
            assert _frame_values(body_frame(rig, other)) == made
        else:
            assert made == _frame_values(shared), field.name
