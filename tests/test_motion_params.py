"""MotionParams from config, and the named presets."""
from __future__ import annotations

import dataclasses

import pytest

from live.config.loader import load_config
from live.config.sections import SCHEMA, MotionSection
from live.errors import ConfigError
from live.motion.params import MotionParams, check_presets, preset_names

REQUIRED = {"e1", "e2", "large_l1", "small_l1", "classical", "country", "jazz"}


def test_defaults_in_the_record_match_config_yaml():
    config = load_config()
    params = MotionParams.from_config(config)
    assert params == MotionParams()
    fields = [f.name for f in dataclasses.fields(MotionParams)]
    assert [k.split(".", 1)[1] for k in SCHEMA if k.startswith("motion.")] == fields
    assert params.as_json() == {k: config["motion"][k] for k in fields}


def test_the_record_is_the_motion_section_with_nothing_restated():
    assert dataclasses.fields(MotionParams) == dataclasses.fields(MotionSection)
    assert dataclasses.asdict(MotionParams()) == dataclasses.asdict(MotionSection())


def test_every_required_preset_exists_and_is_valid():
    config = load_config()
    assert set(preset_names(config)) >= REQUIRED
    check_presets(config["presets"])
    for name in REQUIRED:
        params = MotionParams.from_config(config, name)
        assert params.preset == name
        assert params != MotionParams(preset=name)        # each changes something


def test_paper_presets_order_l1():
    config = load_config()
    p = {n: MotionParams.from_config(config, n) for n in REQUIRED}
    assert p["e1"].l1 > p["e2"].l1
    assert p["large_l1"].l1 > MotionParams().l1 > p["small_l1"].l1
    assert p["country"].bounce > p["classical"].bounce and p["jazz"].sway_deg > p["classical"].sway_deg


def test_preset_from_config_key_and_argument():
    config = load_config()
    config["motion"]["preset"] = "jazz"
    assert MotionParams.from_config(config).preset == "jazz"
    assert MotionParams.from_config(config, "e2").preset == "e2"
    assert MotionParams.from_config(config, "none").l1 == config["motion"]["l1"]


def test_unknown_preset_and_bad_preset_values_are_refused():
    config = load_config()
    with pytest.raises(ConfigError, match="unknown preset 'nope'.*e1"):
        MotionParams.from_config(config, "nope")
    bad = dict(config, presets={"x": {"l1": 7.0}})
    with pytest.raises(ConfigError, match=r"presets.x: motion.l1 = 7.0"):
        MotionParams.from_config(bad)
    with pytest.raises(ConfigError, match="unknown key motion.wobble"):
        check_presets({"x": {"wobble": 1}})


def test_with_overrides_checks_bounds():
    p = MotionParams().with_overrides(bounce=0.9)
    assert p.bounce == 0.9
    with pytest.raises(ConfigError):
        MotionParams().with_overrides(bounce=2.0)
