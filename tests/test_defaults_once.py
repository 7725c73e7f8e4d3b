"""Every default and bound is stated once, in live/config/sections.py: the
stages that take one (the note tracker, the file player, the band, the window,
the theme) read it from there, and no module restates one as a literal."""
from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

from live.config.loader import load_config, with_value
from live.config.sections import (
    SCHEMA,
    SECTIONS,
    MidiSection,
    MotionSection,
    ThruSection,
    ViewSection,
    VmcSection,
)
from live.midi import file_player
from live.midi.notes import TRACKER_KEYS, NoteTracker, retune_tracker, tracker_from_config
from live.runtime.band import PerformerSetup, setups_from_config
from live.view.params import gui_params
from live.view.theme import Theme

ROOT = Path(__file__).resolve().parent.parent
CONFIG = load_config()

def _literal(node: ast.expr) -> bool:
    if isinstance(node, ast.Constant):
        return node.value is not None
    return isinstance(node, (ast.Tuple, ast.List)) and all(_literal(e) for e in node.elts) \
        and bool(node.elts)


def restated_defaults(path: Path) -> list[str]:
    """``.get("name", literal)`` calls where name is a key of some section."""
    keys = {f.name for cls in SECTIONS for f in dataclasses.fields(cls)}
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get" and len(node.args) == 2
                and isinstance(node.args[0], ast.Constant) and node.args[0].value in keys
                and _literal(node.args[1])):
            where = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path.name
            out.append(f"{where}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_no_module_restates_a_default_with_a_literal():
    found: dict[str, list[str]] = {}
    for path in sorted((ROOT / "live").rglob("*.py")):
        hits = restated_defaults(path)
        if hits:
            found[str(path.relative_to(ROOT))] = hits
    assert not found, "restated defaults: " + "; ".join(h for hits in found.values() for h in hits)


def test_the_scan_finds_a_restated_default(tmp_path):
    path = tmp_path / "probe.py"
    path.write_text('def f(c, d):\n    return c.get("lookahead_s", 4.0), c.get("x", 1), '
                    'c.get("fps", d), c.get("weights", [1.0, 1.0])\n')
    assert restated_defaults(path) == ["probe.py:2: c.get('lookahead_s', 4.0)",
                                       "probe.py:2: c.get('weights', [1.0, 1.0])"]


def test_the_tracker_takes_the_midi_section():
    midi = MidiSection.from_config(CONFIG)
    tracker = tracker_from_config(CONFIG, 0, 9)
    assert (tracker.melody, tracker.rhythm, tracker.fixed_tempo) == (0, 9, False)
    assert tracker.tempo_bpm == midi.tempo_bpm
    assert {k: getattr(tracker, k) for k in TRACKER_KEYS} == {
        k: getattr(midi, k) for k in TRACKER_KEYS}
    bare = NoteTracker(melody=0, rhythm=None)        # its own defaults are the section's
    assert (bare.tempo_bpm, bare.chord_window_s, bare.beat_window_s, bare.max_note_s) == (
        midi.tempo_bpm, midi.chord_window_s, midi.beat_window_s, midi.max_note_s)
    fixed = tracker_from_config(CONFIG, 0, None, fixed_bpm=90.0)
    assert (fixed.tempo_bpm, fixed.fixed_tempo) == (90.0, True)


def test_a_changed_midi_section_reaches_new_and_running_trackers():
    config = CONFIG
    for key, value in (("chord_window_s", 0.05), ("beat_window_s", 0.1), ("max_note_s", 3.0),
                       ("tempo_bpm", 100.0)):
        config = with_value(config, f"midi.{key}", value)
    made = tracker_from_config(config, 0, 9)
    assert (made.chord_window_s, made.beat_window_s, made.max_note_s, made.tempo_bpm) == (
        0.05, 0.1, 3.0, 100.0)
    running = tracker_from_config(CONFIG, 0, 9)
    retune_tracker(running, config)
    assert (running.chord_window_s, running.beat_window_s, running.max_note_s) == (0.05, 0.1, 3.0)
    assert running.tempo_bpm == CONFIG["midi"]["tempo_bpm"]    # the tempo follows the music


def test_the_file_player_gap_and_speed_bounds():
    assert file_player.DEFAULT_MIN_GAP_S == CONFIG["thru"]["min_gap_s"] == ThruSection().min_gap_s
    assert file_player.check_speed(2) == 2.0
    for bad in (0.0, 21.0, "fast", True):
        with pytest.raises(ValueError, match=r"speed .*must be a number in \[0.05, 20.0\]"):
            file_player.check_speed(bad)


def test_a_performer_entry_takes_the_setup_defaults():
    vmc = VmcSection.from_config(CONFIG)
    assert PerformerSetup().vmc == (vmc.host, vmc.port)
    assert PerformerSetup().vmc_bundled == vmc.bundle
    [(name, setup)] = setups_from_config(dict(CONFIG, performers=[{"vmc": ":4000"}]))
    assert name == "performer1"
    assert (setup.melody, setup.rhythm, setup.rig) == (
        PerformerSetup().melody, PerformerSetup().rhythm, PerformerSetup().rig)


def test_the_window_parameters_carry_the_section_bounds_and_values():
    params = {p.name: p for p in gui_params(CONFIG)}
    assert params["w2"].value == CONFIG["segment"]["weights"][1]
    assert (params["w2"].lo, params["w2"].hi) == (SCHEMA["segment.weights"].lo,
                                                   SCHEMA["segment.weights"].hi)
    motion = {f.name: f.metadata["check"] for f in dataclasses.fields(MotionSection)}
    for name in ("l1", "l2", "bounce", "sweep", "y_scale"):
        p = params[f"motion.{name}"]
        assert (p.lo, p.hi) == (motion[name].lo, motion[name].hi)
        assert p.value == CONFIG["motion"][name]


def test_the_theme_defaults_are_the_view_section():
    view = ViewSection()
    theme = Theme()
    assert Theme.from_config(CONFIG) == theme == Theme.from_config(None)
    assert (theme.background, theme.right, theme.path) == (
        view.colour_background, view.colour_right, view.colour_path)
    assert (theme.trail_width_px, theme.beat_flash_s) == (view.trail_width_px, view.beat_flash_s)
    changed = with_value(CONFIG, "view.colour_left", [0.1, 0.2, 0.3])
    assert Theme.from_config(changed).left == (0.1, 0.2, 0.3)
