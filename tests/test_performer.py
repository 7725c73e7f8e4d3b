"""live.runtime.performer: how live changes and reloads reach a performer's motion
parameters (found by the control-surface fault tests, tests/test_faults.py)."""
from __future__ import annotations

import pytest

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.runtime.control import apply_param, apply_preset
from live.runtime.performer import Performer, PerformerSpec

RIG = load_rig("adult")


def performer(preset=None, config=None):
    config = config if config is not None else load_config()
    return Performer(PerformerSpec("p", 0, 1, preset=preset), RIG, config, lookahead_s=1.0)


JAZZ = load_config()["presets"]["jazz"]     # the shipped preset's values


def live_change(p, config, name, value):
    config, _ = apply_param(config, name, value)
    p.set_config(config, live=True)
    return config


def test_a_live_change_after_a_live_preset_is_applied():
    config = load_config()
    p = performer(config=config)
    config = apply_preset(config, "jazz")
    p.set_config(config, live=True)
    assert p.motion.l1 == pytest.approx(0.3) and p.motion.preset == "jazz"
    live_change(p, config, "l1", 0.5)
    assert p.motion.l1 == pytest.approx(0.5)        # not jazz's 0.3 laid over it again
    assert p.motion.bounce == pytest.approx(JAZZ["bounce"])    # the rest of the preset stays


def test_a_performers_own_preset_survives_live_changes_and_reloads():
    config = load_config()
    p = performer("jazz", config)
    assert p.motion.l1 == pytest.approx(0.3)
    config = live_change(p, config, "w2", 2.0)      # not a motion key at all
    assert p.motion.l1 == pytest.approx(0.3) and p.motion.preset == "jazz"
    config = live_change(p, config, "nod_deg", 12.0)
    assert p.motion.nod_deg == 12.0 and p.motion.bounce == pytest.approx(JAZZ["bounce"])
    p.set_config(load_config())                     # a reload: rebuilt as at start, preset and all
    assert p.motion.l1 == pytest.approx(0.3) and p.motion.nod_deg == pytest.approx(JAZZ["nod_deg"])


def test_a_reload_naming_no_preset_restores_the_section(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("motion:\n  preset: jazz\n")
    p = performer(config=load_config(path))
    assert p.motion.l1 == pytest.approx(0.3)
    path.write_text("motion:\n  l1: 0.4\n")
    p.set_config(load_config(path))
    assert p.motion.l1 == pytest.approx(0.4) and p.motion.preset == "none"
