"""A plan that reaches the frame thread late is eased in, not stepped to.

The replay runs the live-follow performer as the daemon does, but each new
plan becomes visible to the frames only ``lag`` after the worker made it (a
loaded machine's worker): drawn through ``Handover`` the wrist moves no more
per frame than it does with plans on time; drawn from the plan alone it steps.
And the score planner's next plan, made in time, agrees with the one before
where the frames are (the head and torso resumed from there too), so there is
nothing to ease.
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from live.body.ik import BodyTargets, solve_pose
from live.body.rig import forward_kinematics
from live.config.loader import load_config
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.handover import EASE_S, Handover, eased_weight

ROOT = Path(__file__).parent.parent
DEMO = ROOT / "live" / "data" / "bach_air_bwv1068.mid"
FOLK = ROOT / "tests" / "data" / "midi" / "permissive" / "folk_reel_sally_gardens_cre.mid"
FPS = 60.0
TICK_S = 0.002
START_S = 100.0
SECONDS = 20.0


def _replay(path: Path, rig_name: str, lag_s: float, eased: bool) -> tuple[np.ndarray, Handover]:
    config = copy.deepcopy(dict(load_config()))
    config["live"] = {**config["live"], "follow": "live"}
    data = read_midi(str(path))
    perf = build_performers(config, PerformerSetup(rig=rig_name, vmc=None), data, 0.1, None)[0]
    messages = [m for m in schedule(data) if m[0] <= SECONDS]
    handover = Handover()
    published: list[tuple[float, object]] = []     # (visible from, plan)
    targets: list[BodyTargets] = []
    i, t, next_frame = 0, 0.0, 0.0
    while t <= SECONDS:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(START_S + messages[i][0], messages[i][1])
            i += 1
        perf.advance(START_S + t)
        if not published or published[-1][1] is not perf.plan:
            published.append((t + lag_s, perf.plan))
        while next_frame <= t:
            plan = [p for at, p in published if at <= next_frame][-1] if published[0][0] <= next_frame \
                else published[0][1]
            render = START_S + next_frame - 0.1
            rows = handover.rows(plan, render) if eased else plan.sample_rows(render)
            targets.append(BodyTargets(*(np.array(v) for v in rows[:4]), np.array(rows[4:6])))
            next_frame += 1.0 / FPS
        t += TICK_S
    stacked = BodyTargets(*(np.stack([getattr(b, f) for b in targets])
                            for f in BodyTargets.__dataclass_fields__))
    rig = perf.rig
    wrist = forward_kinematics(rig, solve_pose(rig, stacked)).positions[:, rig.index("r_wrist")]
    return np.linalg.norm(np.diff(wrist, axis=0), axis=1), handover


def test_the_weight_eases_from_one_to_zero():
    w = [eased_weight(s) for s in np.linspace(0.0, EASE_S, 41)]
    assert w[0] == 1.0 and w[-1] == 0.0 and eased_weight(2 * EASE_S) == 0.0
    assert all(a >= b for a, b in zip(w, w[1:], strict=False))
    assert abs(eased_weight(1e-4) - 1.0) < 1e-5       # smooth where it starts


@pytest.mark.parametrize("rig", ["adult", "child", "tall"])
@pytest.mark.parametrize("path", [DEMO, FOLK], ids=["demo", "reel"])
def test_a_late_plan_is_eased_in(path, rig):
    on_time, _ = _replay(path, rig, 0.0, eased=True)
    stepped, _ = _replay(path, rig, 0.035, eased=False)
    eased, handover = _replay(path, rig, 0.035, eased=True)
    print(f"\n{path.stem} {rig}: largest wrist step per frame on time {on_time.max() * 100:.2f} cm, "
          f"35 ms late {stepped.max() * 100:.2f} cm, eased in {eased.max() * 100:.2f} cm; "
          f"{handover.handovers} handovers, widest gap {handover.widest_m * 100:.1f} cm")
    assert handover.handovers > 20
    assert stepped.max() > on_time.max() + 0.005        # late plans, drawn as they come, step
    assert eased.max() <= on_time.max() + 0.002         # eased in, they move as plans on time do
    assert handover.widest_m > 0.005


@pytest.mark.parametrize("path", [DEMO, FOLK], ids=["demo", "reel"])
def test_the_score_planners_next_plan_starts_where_the_body_is(path):
    config = copy.deepcopy(dict(load_config()))
    config["live"] = {**config["live"], "follow": "score"}
    data = read_midi(str(path))
    perf = build_performers(config, PerformerSetup(rig="adult", vmc=None), data, 4.0, None)[0]
    messages = [m for m in schedule(data) if m[0] <= 40.0]
    fields = ("right_wrist", "left_wrist", "torso", "head")
    gaps = {f: 0.0 for f in fields}
    changes, i, t, last = 0, 0, 0.0, perf.plan
    while t <= 40.0:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(START_S + messages[i][0], messages[i][1])
            i += 1
        perf.advance(START_S + t)
        if perf.plan is not last:
            render = START_S + t - 4.0
            old, new = last.sample(render), perf.plan.sample(render)
            for f in fields:
                gaps[f] = max(gaps[f], float(np.abs(getattr(old, f) - getattr(new, f)).max()))
            changes += 1
            last = perf.plan
        t += TICK_S
    print(f"\n{path.stem}: {changes} plans; the largest change where drawn {gaps}")
    assert changes > 10
    # (the torso swayed 2.6 degrees in one frame where a segment came while it settled upright)
    assert max(gaps.values()) < 1e-6, gaps
