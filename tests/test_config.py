"""config.yaml, the schema and the section records stay in step; bad values are refused with bounds."""
from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from live.config import schema
from live.config.loader import (
    NAMED_SECTIONS,
    check_value,
    default_config_path,
    load_config,
    with_value,
)
from live.config.sections import (
    SCHEMA,
    SECTIONS,
    MidiSection,
    ThruSection,
    defaults,
)
from live.config.writer import main as sections_main
from live.config.writer import render_config, section_text, top_level_keys, yaml_value
from live.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent


def test_the_shipped_file_is_the_top_level_config_yaml():
    assert default_config_path() == ROOT / "config.yaml"


def test_every_schema_key_has_a_default_with_a_comment_and_vice_versa():
    text = (ROOT / "config.yaml").read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    keys = {f"{section}.{name}" for section, body in data.items()
            if section not in NAMED_SECTIONS for name in body}
    assert keys == set(SCHEMA)
    for key in SCHEMA:
        name = key.split(".", 1)[1]
        lines = [ln for ln in text.splitlines() if re.match(rf"\s+{re.escape(name)}:", ln)]
        assert lines and all("#" in ln for ln in lines), f"{key} needs a one-line comment"


def test_defaults_load_and_pass_their_own_bounds():
    config = load_config()
    for key, spec in SCHEMA.items():
        section, name = key.split(".", 1)
        spec.check(config[section][name])


def test_user_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("segment:\n  weights: [2, 1, 1, 0]\n")
    config = load_config(path)
    assert config["segment"]["weights"] == (2.0, 1.0, 1.0, 0.0)
    assert config["segment"]["max_notes"] == load_config()["segment"]["max_notes"]


@pytest.mark.parametrize("body, needle", [
    ("segment:\n  max_notes: 0\n", "segment.max_notes = 0: must be an integer in [1, 64]"),
    ("segment:\n  nonsense: 1\n", "unknown key segment.nonsense"),
    ("midi:\n  melody_channel: 17\n", "a channel 1-16 or auto"),
    ("segment:\n  weights: [1, 2]\n", "a list of 4 numbers"),
    ("segment: [1, 2]\n", "section segment must be a mapping"),
    ("segment:\n  min_notes: 30\n  max_notes: 20\n", "min_notes must not exceed"),
    ("segment:\n  max_notes: [\n", "line"),
])
def test_bad_files_are_one_line_naming_the_key(tmp_path, body, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(body)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_missing_user_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_config(tmp_path / "nope.yaml")


def test_live_change_is_checked_and_leaves_the_original_alone():
    config = load_config()
    changed = with_value(config, "segment.ideal_duration", 8)
    assert changed["segment"]["ideal_duration"] == 8.0
    assert config["segment"]["ideal_duration"] == 16.0
    with pytest.raises(ConfigError, match=r"\[1.0, 64.0\]"):
        with_value(config, "segment.ideal_duration", 1000)
    with pytest.raises(ConfigError):
        check_value("segment.weights", "1,2,3,4")
    with pytest.raises(ConfigError):
        check_value("midi.tempo_bpm", True)


# --- one source: live/config/sections.py -----------------------------------------


def test_committed_config_yaml_is_what_the_sections_write():
    text = (ROOT / "config.yaml").read_text(encoding="utf-8")
    assert render_config(text) == text, "run: python -m live.config.writer --write"
    assert sections_main(["--check"]) == 0


def test_config_yaml_holds_the_sections_in_their_order_and_nothing_else():
    keys = top_level_keys((ROOT / "config.yaml").read_text(encoding="utf-8"))
    assert [k for k in keys if k not in NAMED_SECTIONS] == [cls.name for cls in SECTIONS]
    assert set(keys) == {cls.name for cls in SECTIONS} | set(NAMED_SECTIONS)


@pytest.mark.parametrize("edit", [
    ("reach_factor: 0.92 ", "reach_factor: 0.93 "),            # a value
    ("# R*, semitones", "# R*, in semitones"),                  # a comment
    ("  max_notes: 24", "  most_notes: 24"),                    # a key
    ("  fps: 60.0                 # frames per second sent to the sinks\n", ""),  # a missing key
])
def test_any_difference_from_the_sections_is_found_and_rewritten(edit):
    text = (ROOT / "config.yaml").read_text(encoding="utf-8")
    old, new = edit
    assert old in text
    changed = text.replace(old, new, 1)
    assert render_config(changed) == text


def test_a_section_missing_from_the_file_is_written_in_its_place():
    text = (ROOT / "config.yaml").read_text(encoding="utf-8")
    block = section_text(ThruSection)
    assert block in text
    assert render_config(text.replace(block + "\n", "", 1)) == text


def test_loaded_defaults_are_the_records_defaults_value_and_type():
    config = load_config()
    for cls in SECTIONS:
        assert cls.from_config(config) == cls(), cls.name
        for name, value in defaults()[cls.name].items():
            loaded = config[cls.name][name]
            assert loaded == value and type(loaded) is type(value), f"{cls.name}.{name}"


def test_every_default_passes_its_own_checker_unchanged():
    for cls in SECTIONS:
        for f in dataclasses.fields(cls):
            assert f.metadata["check"].check(f.default) == f.default, f"{cls.name}.{f.name}"
            assert f.metadata["doc"] and "\n" not in f.metadata["doc"]


def test_a_typed_section_takes_what_the_config_says():
    config = with_value(load_config(), "midi.tempo_bpm", 90)
    assert MidiSection.from_config(config).tempo_bpm == 90.0
    assert MidiSection.from_config(None) == MidiSection()


def test_yaml_values_read_back_or_are_refused():
    assert yaml_value("") == '""' and yaml_value("127.0.0.1:9000") == "127.0.0.1:9000"
    assert yaml_value("a # b") == '"a # b"' and yaml_value((1.0, 0.5)) == "[1.0, 0.5]"
    assert yaml_value("true") == '"true"' and yaml_value(True) == "true"
    with pytest.raises(ValueError):
        yaml_value(1e-05)      # YAML 1.1 reads 1e-05 as a string


def test_the_schema_table_holds_the_sections_checkers():
    assert SCHEMA["motion.l1"] == schema.Float(0.0, 1.0)


def test_the_writer_rewrites_a_file_that_drifted(tmp_path, capsys):
    text = (ROOT / "config.yaml").read_text(encoding="utf-8")
    path = tmp_path / "config.yaml"
    path.write_text(text.replace("  max_notes: 24", "  max_notes: 25"), encoding="utf-8")
    assert sections_main([str(path), "--check"]) == 1
    assert "differs" in capsys.readouterr().err
    assert sections_main([str(path), "--write"]) == 0
    assert path.read_text(encoding="utf-8") == text
    assert sections_main([str(path)]) == 0 and capsys.readouterr().out == text
