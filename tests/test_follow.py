"""Following a live player (docs/DESIGN.md §3.4), without JACK: real pieces fed
message by message into the daemon's performer on a simulated clock, frames
sampled at the render clock and solved, measured as a viewer would
(live/bench/follow_replay.py). tests/test_follow_jack.py runs the daemon itself."""
from __future__ import annotations

from functools import cache

import mido
import numpy as np
import pytest

from live.bench.follow_replay import measure, replay
from live.body.contact import arm_penetration
from live.config.loader import load_config
from live.midi.notes import NoteTracker
from live.midi.song import DEMO_FILE
from live.runtime.reactive import follows_live
from tests.support.motion_support import MIDI

PIECES = {"demo": str(DEMO_FILE),
          "reel": str(MIDI / "folk_reel_sally_gardens_cre.mid"),
          "rag": str(MIDI / "ragtime_joplin_entertainer_tonejs.mid"),
          "hornpipe": str(MIDI / "folk_hornpipe_boyne_water_cre.mid")}
FRAME_S = 1.0 / 60.0


@cache
def followed(piece: str, lookahead: float, rig: str = "adult"):
    run = replay(PIECES[piece], lookahead, load_config(), rig=rig)
    return run, measure(run)


@pytest.mark.parametrize("piece", list(PIECES))
def test_a_tenth_of_a_second_behind_keeps_the_papers_structure(piece):
    run, m = followed(piece, 0.1)
    assert run.mode == "live"
    # each note's cue and keyframe within the look-ahead plus one frame of its onset
    assert m["cue_latency_max_s"] <= 0.1 + FRAME_S and m["keyframe_latency_max_s"] <= 0.1 + FRAME_S
    assert len(run.cue_latency_s) == sum(1 for k in run.keyframes)
    # sweeps of phrase length, alternating, heights by pitch, a stop at each beat
    assert m["segment_ratio"] <= 1.5, m
    assert m["alternation"] == 1.0
    assert m["pitch_order"] >= 0.8, m
    assert m["beat_stops_seen"] >= 0.9, m
    # no jump and no reversal inside a sweep
    assert m["max_step_m"] <= 0.015, m
    assert m["reversals"] == 0


@pytest.mark.parametrize("lookahead", [0.25, 1.0, 3.0])
def test_every_short_lookahead_follows_live_as_well(lookahead):
    run, m = followed("reel", lookahead)
    assert run.mode == "live"
    assert m["cue_latency_max_s"] <= lookahead + FRAME_S
    assert m["segment_ratio"] <= 1.5 and m["pitch_order"] >= 0.8 and m["beat_stops_seen"] >= 0.9
    assert m["max_step_m"] <= 0.015 and m["reversals"] == 0


@pytest.mark.parametrize("piece", ["demo", "rag"])
def test_the_default_lookahead_steps_no_further_than_the_offline_motion(piece):
    """At 4 s the score planner follows, committing some segments early: where
    a plan is replaced or resumed, the hand steps no further between two 60 fps
    frames than the offline render's own largest step (its beats' stops and V's)."""
    live, m = followed(piece, 4.0)
    offline, m_offline = followed(piece, 1000.0)
    assert live.mode == offline.mode == "score"
    assert m["max_step_m"] <= 1.05 * m_offline["max_step_m"], (m["max_step_m"], m_offline["max_step_m"])


@pytest.mark.parametrize("rig", ["adult", "child", "tall"])
def test_live_motion_stays_human_and_out_of_the_body_on_every_rig(rig):
    run, m = followed("demo", 0.1, rig)
    params = load_config()["motion"]
    v = np.diff(run.wrist, axis=0) / FRAME_S
    acc = np.linalg.norm(np.diff(v, axis=0), axis=1) / FRAME_S
    assert np.linalg.norm(v, axis=1).max() <= params["wrist_speed_max"]
    assert np.percentile(acc, 99.5) <= params["wrist_accel_max"]
    assert arm_penetration(run.rig, run.positions, run.rotations).max() <= 0.0
    # the left hand takes part (long notes) but does not move all the time
    moving = np.linalg.norm(np.diff(run.left, axis=0), axis=1) / FRAME_S > 0.02
    assert 0.02 <= moving.mean() <= 0.6, moving.mean()
    # head and torso nod and sway on beats
    head = run.rotations[:, run.rig.index("skullbase")]
    assert np.ptp(head, axis=0).max() > 0.01


def test_the_planner_follows_the_lookahead_unless_set():
    config = load_config()
    assert follows_live(config, 0.1) and follows_live(config, 3.9)
    assert not follows_live(config, 4.0)          # the default: offline-equal (tests/test_live_equals_offline.py)
    config["live"]["follow"] = "score"
    assert not follows_live(config, 0.1)
    config["live"]["follow"] = "live"
    assert follows_live(config, 20.0)


def test_a_note_is_handed_on_at_its_onset_once_its_beat_is_settled():
    tracker = NoteTracker(melody=0, rhythm=9, beat_window_s=0.04, chord_window_s=0.02)
    tracker.feed(1.0, mido.Message("note_on", channel=0, note=60, velocity=90))
    tracker.feed(1.01, mido.Message("note_on", channel=9, note=36, velocity=90))
    assert tracker.onsets(1.03) == []                 # its beat window is still open
    first = tracker.onsets(1.05)
    assert [(n.pitch, n.is_beat) for n in first] == [(60, True)]
    assert first[0].duration_s == pytest.approx(0.05)  # provisional: as long as it has sounded
    assert tracker.onsets(1.5) == []                  # once only
    tracker.feed(2.0, mido.Message("note_off", channel=0, note=60))
    tracker.feed(2.5, mido.Message("note_on", channel=0, note=64, velocity=90))
    later = tracker.onsets(2.6)
    assert [(n.is_rest, n.pitch) for n in later] == [(True, None), (False, 64)]
    # the final notes still come, once ended
    final = tracker.advance(3.0)
    assert [(n.pitch, round(n.duration_s, 3)) for n in final][:1] == [(60, 1.0)]


def test_a_flood_is_followed_without_a_fault_and_in_bounded_memory():
    """5000 messages/s into the live performer (tests/support/midi_flood.py's mix:
    chords, notes no note-off ends, rhythm, clock, controls): it keeps planning,
    every melody onset gets its cue, the plan's history stays bounded, the hand
    stays finite and near the body."""
    import itertools

    from live.runtime.band import PerformerSetup, build_performers
    from tests.support.midi_flood import flood_messages

    perf = build_performers(load_config(), PerformerSetup(melody=1, rhythm=2, vmc=None), None,
                            0.1, 120.0)[0]
    cues, parts = 0, []
    t = 10.0
    for k, message in enumerate(itertools.islice(flood_messages(10**9), 45000)):
        t += 1.0 / 5000.0
        perf.feed(t, message)
        if k % 25 == 0:                               # the worker's 5 ms tick
            perf.advance(t)
            cues += sum(e.kind == "note" for e in perf.take_events())
            parts.append(len(perf.plan.right.parts))
            hand = np.array(perf.plan.right.sample_one(t - 0.1))
            assert np.isfinite(hand).all() and np.linalg.norm(hand - perf.rig.shoulder("right")) < 1.0
    assert cues > 100 and perf.notes_seen > 100
    # the history behind the render clock is KEEP_PAST_S (6 s): full by 7 s, then level
    full = parts[int(len(parts) * 7 / 9)]
    assert max(parts[int(len(parts) * 7 / 9):]) <= 1.15 * full + 20, (full, max(parts))


def _revoiced(path: str, velocity: int, out) -> str:
    """The piece with every note's velocity set to ``velocity``."""
    midi = mido.MidiFile(path)
    for track in midi.tracks:
        for i, msg in enumerate(track):
            if msg.type == "note_on" and msg.velocity > 0:
                track[i] = msg.copy(velocity=velocity)
    midi.save(out)
    return str(out)


@pytest.mark.parametrize("piece", ["demo", str(MIDI / "folk_english_william_and_nancy_magenta.mid")])
def test_a_live_player_at_ff_plays_broader_and_further_than_at_pp(piece, tmp_path):
    """Live follow sizes each sweep by the loudness heard so far: the same
    music at velocity 112 against 35 sweeps wider and travels further, with no
    bigger step than the follow's own limit."""
    path = PIECES.get(piece, piece)
    figures = {}
    for velocity in (35, 112):
        run = replay(_revoiced(path, velocity, tmp_path / f"v{velocity}.mid"), 0.1, load_config())
        sweeps: dict[int, list[float]] = {}
        for key in run.keyframes:
            sweeps.setdefault(key.sweep, []).append(float(key.point[0]))
        width = float(np.median([np.ptp(x) for x in sweeps.values() if len(x) >= 3]))
        step = np.linalg.norm(np.diff(run.wrist, axis=0), axis=1)
        figures[velocity] = (step.sum() / run.duration_s, width)
        assert step.max() <= 0.015, (velocity, step.max())
    path_ratio = figures[112][0] / figures[35][0]
    width_ratio = figures[112][1] / figures[35][1]
    assert path_ratio >= 1.25 and width_ratio >= 1.3, (path_ratio, width_ratio)
