"""The sampling kernels (live/motion/sampling.py): as plain Python
(``NUMBA_DISABLE_JIT=1``, in a subprocess) they give the compiled numbers, and
the compiled pieces match an independent numpy reference (the vectorised
Bezier, profile and arc-table maths of live/motion/bezier.py)."""
from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from live.motion import bezier
from live.motion.speed_profiles import arc_share, profiles
from live.motion.timeline import make_pieces
from tests.support.motion_support import planned
from tests.support.plain_python import run_script

# what both runs sample: a real plan's rows, its four timelines, the idle and
# random pieces, at times before, through and after the music
SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    from live.motion.timeline import make_pieces
    from live.motion.speed_profiles import profiles
    from tests.support.motion_support import planned

    def sampled():
        P = planned("demo")
        plan = P.plan
        times = np.linspace(-1.0, P.song.duration_s + 2.0, 240)
        rng = np.random.default_rng(5)
        n = 7
        t0 = np.cumsum(rng.uniform(0.1, 0.6, n))
        p = make_pieces(t0, t0 + rng.uniform(0.05, 0.4, n), rng.normal(size=(n, 4, 3)),
                        profiles(rng.integers(0, 2, n), rng.integers(0, 3, n), 0.1, 0.6),
                        np.zeros(3))
        many = plan.sample_many(times)
        return {"rows": np.stack([plan.sample_rows(float(t)) for t in times]),
                "right": many.right_wrist, "hands": many.hands,
                "line_right": plan.right.sample(times), "line_left": plan.left.sample(times),
                "nod": plan.nod.sample(times), "sway": plan.sway.sample(times),
                "idle": plan.idle_many(times), "pieces": p.sample(times),
                "one": np.array([p.sample_one(float(t)) for t in times]), "arc": p.arc}

    if __name__ == "__main__":
        np.savez(sys.argv[1], **sampled())
""")


def _run(tmp_path: Path, disable_jit: bool) -> dict[str, np.ndarray]:
    return run_script(SCRIPT, tmp_path, disable_jit, timeout=600)


def test_the_kernels_as_plain_python_give_the_compiled_numbers(tmp_path):
    plain = _run(tmp_path, disable_jit=True)
    compiled = _run(tmp_path, disable_jit=False)
    assert plain.keys() == compiled.keys()
    for name in plain:
        assert plain[name].shape == compiled[name].shape, name
        # the same IEEE arithmetic (no fastmath); compiled sums may round differently
        assert np.abs(plain[name] - compiled[name]).max() < 1e-12, name
    assert np.abs(compiled["idle"]).max() > 0.0 and np.abs(compiled["hands"]).max() > 0.0
    assert np.array_equal(compiled["rows"][:, 0], compiled["right"])


def _reference(p, times: np.ndarray) -> np.ndarray:
    """Pieces at ``times`` the vectorised way: each time's piece by a sorted
    search, its time share, the profile's arc share, the table inverted by
    numpy's interpolation, the Bezier point."""
    table, _ = bezier.arc_table(p.ctrl)
    i = np.searchsorted(p.t0, times, side="right") - 1
    before = i < 0
    i = np.maximum(i, 0)
    x = np.where(before, 0.0, np.clip((times - p.t0[i]) / p.dur[i], 0.0, 1.0))
    sigma = arc_share(p.prof[i], x)
    grid = np.linspace(0.0, 1.0, bezier.ARC_SAMPLES + 1)
    u = np.array([np.interp(s, table[k], grid) for s, k in zip(sigma, i, strict=True)])
    return bezier.point(p.ctrl[i], u)


def test_pieces_match_the_vectorised_reference():
    rng = np.random.default_rng(11)
    n = 9
    t0 = np.cumsum(rng.uniform(0.1, 0.6, n))
    p = make_pieces(t0, t0 + rng.uniform(0.05, 0.4, n), rng.normal(size=(n, 4, 3)),
                    profiles(rng.integers(0, 2, n), rng.integers(0, 3, n), 0.1, 0.6), np.zeros(3))
    times = np.linspace(-1.0, t0[-1] + 1.0, 2001)
    assert np.abs(p.arc - bezier.arc_table(p.ctrl)[0]).max() < 1e-12
    assert np.abs(p.sample(times) - _reference(p, times)).max() < 1e-12


def test_a_plan_line_matches_its_parts_sampled_alone():
    P = planned("reel")
    times = np.linspace(-2.0, P.song.duration_s + 2.0, 1500)
    for line in (P.plan.right, P.plan.left, P.plan.nod, P.plan.sway):
        which = np.maximum(np.searchsorted(np.asarray(line.starts), times, side="right") - 1, 0)
        got = line.sample(times)
        for k in np.unique(which):
            part = line.parts[k]
            want = part.sample(times[which == k])
            if hasattr(part, "t0") and len(part):        # Pieces: the independent reference too
                assert np.abs(_reference(part, times[which == k]) - want).max() < 1e-12
            assert np.abs(got[which == k] - want).max() < 1e-12
