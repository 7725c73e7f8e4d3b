"""The ``auto`` style follows the music: classical on the air and the prelude,
country on the reel, swing on swung drum grooves, in small steps per segment,
the same live as offline, and within the body's and the speed limits on every rig."""
from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.config.sections import AUTO_ANCHORS
from live.errors import ConfigError
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.midi.song import load_song
from live.motion.expression import BOUNDS
from live.motion.params import AutoParams, MotionParams
from live.motion.planner import plan_song
from live.motion.style import HEAD_SWING, Style, StyleState, styled
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.control import apply_param, apply_preset
from live.runtime.performer import Performer, PerformerSpec
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.demo_piece import BPM, PIECE_S, first_bars
from tests.support.motion_support import (
    DEPTH_LIMIT,
    HIGH_FPS,
    MAX_UPPER_ARM_DEG,
    MIDI,
    PIECES,
    VIEW_FPS,
    beat_times,
    config,
    nod_and_sway_deg,
    planned,
    song,
    stop_hardness,
    worst_depth,
    wrist_path,
)

RENDERED = MIDI.parent / "rendered"
FILES = {
    **{k: PIECES[k] for k in ("demo", "folk", "reel")},
    "prelude": str(RENDERED / "classical_bach_wtc1_prelude1_bwv846_mutopia.mid"),
    "rag": str(MIDI / "ragtime_joplin_entertainer_tonejs.mid"),
    "hornpipe": str(MIDI / "folk_hornpipe_boyne_water_cre.mid"),
    "jazz": str(MIDI / "drums_jazz_120bpm_gmd.mid"),
    "shuffle": str(MIDI / "drums_blues_shuffle_112bpm_gmd.mid"),
}
STRAIGHT = ("demo", "folk", "reel", "prelude", "rag")


@cache
def auto() -> AutoParams:
    return MotionParams.from_config(config(), "auto")


@cache
def chosen(piece: str) -> tuple[Style, ...]:
    """What auto chooses per segment (the planner's own call, without the plan)."""
    s = load_song(FILES[piece], config=config())
    segments = segment_notes(s.notes, SegmentParams.from_config(config()).for_notes(s.notes))
    state, out = StyleState(), []
    for seg in segments:
        _, state, style = styled(auto(), state, seg.notes, seg.start_s, seg.end_s)
        out.append(style)
    return tuple(out)


def _weights(piece: str) -> np.ndarray:
    return np.array([s.weights for s in chosen(piece)])


def test_auto_is_a_preset_that_carries_its_anchors():
    p = auto()
    assert isinstance(p, AutoParams) and p.preset == "auto"
    assert p.anchor("country") == config()["presets"]["country"]
    assert "anchors" not in p.as_json() and p.as_json()["preset"] == "auto"
    assert type(MotionParams.from_config(config(), "jazz")) is MotionParams


@pytest.mark.parametrize("piece", ["demo", "prelude"])
def test_auto_plays_the_air_and_the_prelude_classical(piece):
    w = _weights(piece)
    assert w[:, 0].mean() > 0.9, w.mean(axis=0)
    assert w[:, 2].max() < 0.05        # sixteenth runs and dotted rhythms are not swing


def test_auto_moves_like_classical_on_the_air_and_like_country_on_the_reel():
    """On the planned motion: the measures of tests/test_styles.py."""
    measures = {}
    for piece in ("demo", "reel"):
        for preset in ("classical", "country", "auto"):
            p = planned(piece, "adult", preset)
            measures[piece, preset] = (stop_hardness(p), *nod_and_sway_deg(p))
    for piece, like, other in (("demo", "classical", "country"), ("reel", "country", "classical")):
        a, b, c = measures[piece, "auto"], measures[piece, like], measures[piece, other]
        for k in range(3):    # nearer the preset a musician would choose than the other one
            assert abs(a[k] - b[k]) < 0.25 * abs(c[k] - b[k]), (piece, k, a, b, c)
    reel = planned("reel", "adult", "auto")
    assert np.mean([sp.style.weights[1] for sp in reel.plan.plans]) > 0.9


def test_the_dance_tunes_lean_country_the_rag_classical_and_their_style_moves():
    folk, rag = _weights("folk"), _weights("rag")
    assert folk[:, 1].mean() > 0.6 and folk[:, 0].mean() > 0.1      # between, nearer country
    assert rag[:, 0].mean() > 0.6 and rag[:, 1].max() > 0.3          # its busy strains go livelier
    # the planned folk tune's measures sit between classical's and country's
    m = {k: stop_hardness(planned("folk", "adult", k)) for k in ("classical", "country", "auto")}
    assert m["classical"] < m["auto"] <= m["country"], m


@pytest.mark.parametrize("piece", ["jazz", "shuffle", "hornpipe"])
def test_auto_swings_on_swung_music(piece):
    styles = chosen(piece)
    w = _weights(piece)
    assert w[:, 2].max() > 0.8, w[:, 2]
    swung = [dict(s.values)["swing"] for s in styles if s.weights[2] > 0.8]
    assert all(HEAD_SWING[0] <= v <= HEAD_SWING[1] + 0.02 for v in swung), swung


@pytest.mark.parametrize("piece", STRAIGHT)
def test_straight_music_never_swings(piece):
    assert all(dict(s.values)["swing"] == 0.0 for s in chosen(piece))


@pytest.mark.parametrize("piece", list(FILES))
def test_the_style_changes_by_small_steps_within_the_anchors_and_bounds(piece):
    styles = chosen(piece)
    anchors = [auto().anchor(name) for name in AUTO_ANCHORS]
    w = _weights(piece)
    assert np.allclose(w.sum(axis=1), 1.0) and (w >= -1e-12).all()
    assert np.abs(np.diff(w, axis=0)).max() <= 0.2
    values = [dict(s.values) for s in styles]
    for key in values[0]:
        if key == "swing":
            continue
        seen = [a.get(key, getattr(auto(), key)) for a in anchors]
        lo, hi = min(seen), max(seen)
        v = np.array([d[key] for d in values])
        assert (v >= lo - 1e-9).all() and (v <= hi + 1e-9).all(), key
        assert (v >= BOUNDS[key][0]).all() and (v <= BOUNDS[key][1]).all(), key
        assert np.abs(np.diff(v)).max(initial=0.0) <= 0.2 * (hi - lo) + 1e-9, key


def test_the_plan_is_planned_with_the_values_auto_chose():
    P = planned("folk", "adult", "auto")
    for sp in P.plan.plans[:20]:
        for key, value in sp.style.values:
            assert getattr(sp.params, key) == value


@pytest.mark.parametrize("rig", ["adult", "child", "tall"])
@pytest.mark.parametrize("piece", ["demo", "reel"])
def test_no_arm_enters_the_body_under_auto(piece, rig):
    depth = worst_depth(piece, rig, "auto")
    assert depth.max() < DEPTH_LIMIT, f"{depth.max() * 100:.1f} cm at frame {depth.argmax()}"


@pytest.mark.parametrize("rig", ["adult", "child", "tall"])
@pytest.mark.parametrize("piece", ["demo", "reel"])
def test_wrist_speed_stays_human_and_beats_stop_under_auto(piece, rig):
    P = planned(piece, rig, "auto")
    t, w = wrist_path(P, HIGH_FPS)
    v = np.linalg.norm(np.diff(w, axis=0), axis=-1) * HIGH_FPS
    assert v.max() <= P.params.wrist_speed_max * 1.02, (v.max(), t[v.argmax()])
    seen = []
    for tb in beat_times(P):
        grid = (np.floor(tb * VIEW_FPS) + np.arange(-3, 4)) / VIEW_FPS
        g = np.linalg.norm(np.diff(P.joint(grid, "r_wrist"), axis=0), axis=-1) * VIEW_FPS
        seen.append(g[2:5].min() < max(0.02, 0.1 * g[:2].max()))
    assert np.mean(seen) >= 0.95, np.mean(seen)


@pytest.mark.parametrize("rig", ["adult", "child", "tall"])
@pytest.mark.parametrize("piece", ["demo", "reel"])
def test_upper_arms_turn_at_human_speed_under_auto(piece, rig):
    P = planned(piece, rig, "auto")
    _, rot = P.fk(np.arange(0.0, P.song.duration_s + 1.0, 1.0 / VIEW_FPS))
    for joint in ("r_shoulder", "l_shoulder"):
        q = rot[:, P.rig.index(joint)]
        deg = np.degrees(2.0 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0.0, 1.0)))
        if (piece, rig) == ("reel", "child"):   # as tests/test_arm_speed.py allows it
            assert (deg > MAX_UPPER_ARM_DEG).mean() < 0.01 and deg.max() < 18.0, (joint, deg.max())
        else:
            assert deg.max() <= MAX_UPPER_ARM_DEG, f"{joint}: {deg.max():.1f} deg at frame {deg.argmax()}"


def test_live_plays_what_offline_plans_under_auto(tmp_path):
    path = first_bars(tmp_path)
    cfg = load_config()
    cfg["motion"]["preset"] = "auto"
    song = load_song(path, melody=1, rhythm=2, config=cfg)
    seg_params = SegmentParams.from_config(cfg).for_notes(song.notes)
    cfg["segment"]["rho_ref"] = seg_params.rho_ref
    offline = plan_song(segment_notes(song.notes, seg_params), load_rig("adult"), MotionParams.from_config(cfg))
    perf = build_performers(cfg, PerformerSetup(melody=1, rhythm=2), None, PIECE_S + 2.0, BPM)[0]
    start = 100.0
    for t, message in schedule(read_midi(path)):
        perf.feed(start + t, message)
        perf.advance(start + t)
    perf.finish(start + t + 1.0)
    styles = [p.style for p in perf.plan.plans]
    assert len(styles) >= 2 and all(s is not None for s in styles)
    times = np.arange(0.5, song.notes[-1].onset_s, 1.0 / 60.0)
    d = np.linalg.norm(offline.world_right(times) - perf.plan.world_right(times + start), axis=1)
    assert np.percentile(d, 99) < 0.003 and d.max() < 0.02, (np.percentile(d, 99), d.max())
    live_energy = [s.energy for s in styles]
    offline_energy = [p.style.energy for p in offline.plans][-len(live_energy):]
    assert np.allclose(live_energy, offline_energy, atol=1e-6)


def test_following_live_plays_the_style_auto_reads():
    """A short look-ahead follows live (live/runtime/reactive.py): its notes
    are played with the style the committed segments read, country on the reel
    (nods like country's, beyond the motion section's), the structure kept."""
    from live.bench.follow_replay import measure, replay
    nod = {}
    for preset in ("none", "auto"):
        cfg = load_config()
        cfg["motion"]["preset"] = preset
        run = replay(PIECES["reel"], 0.1, cfg)
        m = measure(run)
        assert run.mode == "live"
        assert m["alternation"] == 1.0 and m["beat_stops_seen"] >= 0.9, m
        assert m["max_step_m"] <= 0.015 and m["reversals"] == 0, m
        head = run.rotations[:, run.rig.index("skullbase")]
        nod[preset] = float(np.percentile(np.abs(head[:, 0]), 99))
    assert nod["auto"] > 1.5 * nod["none"], nod


def test_a_live_preset_change_to_auto_and_back(tmp_path):
    cfg = load_config()
    perf = Performer(PerformerSpec("solo", 1, 2), planned("demo").rig, cfg, 4.0)
    to_auto = apply_preset(cfg, "auto")
    perf.set_config(to_auto, live=True)
    assert isinstance(perf.motion, AutoParams) and perf.motion.preset == "auto"
    assert perf.motion.pinned == ()
    knob = apply_param(to_auto, "l1", 0.5)[0]   # a knob under auto: the blend leaves it
    perf.set_config(knob, live=True)
    assert perf.motion.pinned == ("l1",)
    seg = song("reel")[1][3]
    params, _, style = styled(perf.motion, StyleState(), seg.notes, seg.start_s, seg.end_s)
    assert params.l1 == 0.5 and "l1" not in dict(style.values)
    assert params.bounce == dict(style.values)["bounce"] != cfg["motion"]["bounce"]
    to_auto = knob
    perf.set_config(apply_preset(to_auto, "jazz"), live=True)
    assert type(perf.motion) is MotionParams and perf.motion.preset == "jazz"
    assert perf.motion.swing == cfg["presets"]["jazz"]["swing"]
    with pytest.raises(ConfigError, match="lacks jazz"):   # refused before any performer sees it
        apply_preset(dict(cfg, presets={"classical": {}, "country": {}}), "auto")


def test_render_json_says_what_auto_chose(tmp_path):
    from live.cli import main
    out = tmp_path / "demo.json"
    assert main(["render", "demo", "--preset", "auto", "-o", str(tmp_path / "demo.bvh"),
                 "--json", str(out), "--fps", "10"]) == 0
    doc = json.loads(Path(out).read_text())
    assert doc["preset"] == "auto"
    style = doc["sweeps"][0]["style"]
    assert set(style["weights"]) == set(AUTO_ANCHORS) and "stop_fraction" in style["values"]
    assert style["weights"]["classical"] > 0.9
    plain = tmp_path / "plain.json"
    assert main(["render", "demo", "-o", str(tmp_path / "p.bvh"), "--json", str(plain),
                 "--fps", "10"]) == 0
    assert "style" not in json.loads(plain.read_text())["sweeps"][0]
