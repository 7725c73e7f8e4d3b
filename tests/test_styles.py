"""Styles that differ by a measured margin, a swing feel for jazz, the paper's
E1/E2 contrast, and a seeded variation of repeated passages."""
from __future__ import annotations

import numpy as np
import pytest

from live.motion.keyframes import Kind
from tests.support.motion_support import (
    HIGH_FPS,
    RIGS,
    nod_and_sway_deg,
    planned,
    speed_along,
    stop_hardness,
)


@pytest.mark.parametrize("piece", ["demo", "folk"])
def test_classical_country_and_jazz_differ_by_a_margin(piece):
    P = {name: planned(piece, "adult", name) for name in ("classical", "country", "jazz")}
    hard = {k: stop_hardness(p) for k, p in P.items()}
    nod, sway = {}, {}
    for k, p in P.items():
        nod[k], sway[k] = nod_and_sway_deg(p)
    # stop hardness: classical brakes gently, country stops dead, jazz between
    assert hard["classical"] * 1.4 < hard["jazz"] and hard["jazz"] * 1.2 < hard["country"], hard
    # nods: country's are big, classical's calm
    assert nod["country"] > 2.0 * nod["jazz"] > 2.0 * nod["classical"], nod
    # sway: jazz's body moves most
    assert sway["jazz"] > 1.8 * max(sway["country"], sway["classical"]), sway


def test_jazz_swings_the_head():
    """With swing the head is back up at the swung off-beat (2/3 of the way to
    the next nod); straight, it is still rising there."""
    swung, straight = planned("demo", "adult", "jazz"), planned("demo", "adult", "jazz",
                                                                (("swing", 0.0),))
    h = max(swung.params.nod_s, swung.params.min_reversal_s)
    swing = swung.params.swing
    probe = []
    for sp in swung.plan.plans:             # consecutive beats inside one segment
        beats = sp.keyframes.times[sp.keyframes.kinds == Kind.BEAT]
        for a, b in zip(beats, beats[1:], strict=False):
            t = a + swing * (b - a) + 0.05      # just after the swung off-beat ...
            if t < b - h - 0.05:                # ... before the next nod's fall
                probe.append(t)
    assert len(probe) >= 3
    probe = np.array(probe)
    up_swung = np.abs(swung.plan.sample_many(probe).head[:, 0])
    up_straight = np.abs(straight.plan.sample_many(probe).head[:, 0])
    assert np.median(up_swung) < 1e-6
    assert np.median(up_straight) > 1e-3


@pytest.mark.parametrize("rig", RIGS)
def test_e1_travels_half_again_as_far_as_e2_and_stays_in_reach(rig):
    e1, e2 = planned("demo", rig, "e1"), planned("demo", rig, "e2")
    path = [float(speed_along(P)[1].sum() / HIGH_FPS) for P in (e1, e2)]
    assert path[0] >= 1.5 * path[1], path
    t = np.arange(0.0, e1.song.duration_s, 1.0 / HIGH_FPS)
    wrist = e1.joint(t, "r_wrist")
    planned_wrist = e1.plan.world_right(t)
    assert np.abs(wrist - planned_wrist).max() < 1e-6      # the IK reaches every point


def _repeats(P):
    """Pairs of segments with the same notes (pitch, duration, beat) and
    direction after the same segment (how the hand arrives shapes the speed fit)."""
    def notes_of(sp):
        notes = P.song.notes[sp.note_start:sp.note_start + len(sp.keyframes)]
        return tuple((n.pitch, round(n.duration, 3), n.is_beat) for n in notes)

    def key(k):
        sp = P.plan.plans[k]
        return (sp.direction, notes_of(sp), notes_of(P.plan.plans[k - 1]) if k else ())
    seen: dict[tuple, int] = {}
    pairs = []
    for k, sp in enumerate(P.plan.plans):
        if len(sp.keyframes) < 3:
            continue
        if key(k) in seen:
            pairs.append((seen[key(k)], k))
        else:
            seen[key(k)] = k
    return pairs


def test_variation_zero_repeats_exactly_and_above_zero_differs_but_stays_close():
    fixed = planned("folk", "adult", None, (("variation", 0.0), ("dynamics", 0.0)))
    varied = planned("folk", "adult", None, (("variation", 0.4), ("dynamics", 0.0)))
    pairs = _repeats(fixed)
    assert len(pairs) >= 5
    same, diff, width = [], [], []
    for a, b in pairs:
        pa, pb = fixed.plan.plans[a].keyframes.points, fixed.plan.plans[b].keyframes.points
        same.append(np.abs(pa - pb).max())
        va, vb = varied.plan.plans[a].keyframes.points, varied.plan.plans[b].keyframes.points
        diff.append(np.abs(va - vb).max())
        width.append(np.ptp(va[:, 0]) / max(np.ptp(vb[:, 0]), 1e-9))
    assert max(same) < 1e-3, max(same)
    assert np.median(diff) > 0.005, np.median(diff)
    assert all(0.8 < w < 1.25 for w in width), width
    # deterministic: the same seed gives the same motion
    again = planned("folk", "adult", None, (("variation", 0.4), ("dynamics", 0.0), ("preset", "none")))
    assert np.array_equal(again.plan.plans[5].right.ctrl, varied.plan.plans[5].right.ctrl)
