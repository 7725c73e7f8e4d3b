"""The planner's fit kernels (live/motion/fits.py): as plain Python
(``NUMBA_DISABLE_JIT=1``, in a subprocess) they give the compiled plan, each
fit's decisions included (the reach fit's factor, the speed fit's amplitude,
the shrink), on the demo and the reel; and the kernels called directly on
chains that leave reach and parts over the speed limits."""
from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from tests.support.plain_python import run_script

SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    from live.motion import fits
    from live.motion.reach import CHECK_BASIS, FIT_STEPS, MARGIN, body_frame
    from tests.support.motion_support import planned

    def fitted():
        out = {}
        for piece in ("demo", "reel"):
            P = planned(piece)
            plans = P.plan.plans
            out[piece + "_right"] = np.concatenate([np.concatenate(
                [sp.right.t0, sp.right.dur, sp.right.ctrl.ravel(), sp.right.prof.ravel()])
                for sp in plans])
            out[piece + "_chain"] = np.concatenate([sp.chain.ravel() for sp in plans])
            out[piece + "_fits"] = np.array([(sp.y_factor, sp.shrunk, len(sp.right))
                                             for sp in plans], dtype=float)
        # the kernels on their own: a chain pushed out of reach, bisected ...
        P = planned("reel")
        frame = body_frame(P.rig, P.params)
        factors, rooms = [], []
        for sp in P.plan.plans[:8]:
            q = np.vstack([sp.chain[:, 0], sp.chain[-1:, 3]])
            q[1:, 1] = frame.y_mid + 3.0 * (q[1:, 1] - frame.y_mid)
            n = len(q)
            times = np.linspace(sp.start_s - 0.3, sp.end_s, n)
            shapes = (np.arange(n) % 2).astype(np.int64)
            dirs = np.where(np.arange(n) % 2, 1.0, -1.0)
            for skip in (False, True):
                m = n - int(skip)
                factors.append(fits.reach_bisected(
                    q, frame.y_mid, skip, times[-m:], shapes[-m:], np.full(m, 80.0), dirs[-m:],
                    np.array([0.6, -0.8, 0.0]), np.zeros(3), 0.12, 0.09, 0.4, 1.8, CHECK_BASIS,
                    frame.shoulder, frame.radius, MARGIN, 0.02, FIT_STEPS))
            # ... and a part's pieces checked against limits it breaks
            r = sp.right
            at = np.arange(r.start, r.end, 1.0 / 240.0)
            brake = np.arange(len(at) - 5) % 7 == 0
            rooms.append(fits.speed_room(r.t0, r.t0 + r.dur, r.ctrl, r.prof, r.hold, at,
                                         1.0 / 240.0, brake, 4, 0.3, 2.0, 0.93))
        out["factors"], out["rooms"] = np.array(factors), np.array(rooms)
        return out

    if __name__ == "__main__":
        np.savez(sys.argv[1], **fitted())
""")


def _run(tmp_path: Path, disable_jit: bool) -> dict[str, np.ndarray]:
    return run_script(SCRIPT, tmp_path, disable_jit, timeout=900)


def test_the_fit_kernels_as_plain_python_give_the_compiled_plan(tmp_path):
    plain = _run(tmp_path, disable_jit=True)
    compiled = _run(tmp_path, disable_jit=False)
    assert plain.keys() == compiled.keys()
    for name in plain:
        assert plain[name].shape == compiled[name].shape, name
        # the same IEEE arithmetic (no fastmath): a fit's decision never flips
        assert np.abs(plain[name] - compiled[name]).max() < 1e-12, name
    for piece in ("demo", "reel"):
        fitted = compiled[piece + "_fits"]
        assert np.all(fitted[:, 0] > 0.0) and np.all(fitted[:, 0] <= 1.0)
    # the direct calls meet both answers: chains brought into reach, parts too fast
    assert np.all(compiled["factors"] < 1.0) and np.all(compiled["factors"] > 0.02)
    assert np.any(compiled["rooms"] < 1.0)
