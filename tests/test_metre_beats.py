"""Beats from the metre (docs/DESIGN.md §1, ``midi.metre_beats``): where the
rhythm part is silent or never meets the melody, a melody note on a beat of
the metre is a beat; where the rhythm part does meet it, nothing changes."""
from __future__ import annotations

from functools import cache
from pathlib import Path

import mido
import numpy as np
import pytest

from live.body.contact import arm_penetration
from live.body.ik import solve_pose
from live.body.rig import forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.notes import METRE, RHYTHM, NoteTracker, tracker_from_config
from live.midi.smf import read_midi
from live.midi.song import load_song, pick_channels, resolve_path
from live.midi.sources import file_schedule
from live.motion.keyframes import Kind
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams

DATA = Path(__file__).resolve().parent / "data" / "midi"
PRELUDE = DATA / "rendered/classical_bach_wtc1_prelude1_bwv846_mutopia.mid"
BAND = DATA / "permissive/rock_multitrack_with_drums_magenta.mid"
RIGS = ("adult", "child", "tall")
CLOCK = mido.Message("clock")
BEAT_S = 0.5                       # 120 bpm, a quarter note
CLOCK_S = BEAT_S / 24


def config(mode: str) -> dict:
    base = load_config()
    return {**base, "midi": {**base["midi"], "metre_beats": mode}}


def on(note, channel=0):
    return mido.Message("note_on", note=note, velocity=80, channel=channel)


def off(note, channel=0):
    return mido.Message("note_off", note=note, channel=channel)


def stream(melody_at, rhythm_at, beats=32):
    """MIDI clock at 120 bpm over ``beats`` quarters, melody eighths (100 ms long)
    at the given beat positions, rhythm hits at theirs."""
    events = [(k * CLOCK_S, CLOCK) for k in range(24 * beats)]
    for b in melody_at:
        events += [(b * BEAT_S, on(72)), (b * BEAT_S + 0.1, off(72))]
    for b in rhythm_at:
        events += [(b * BEAT_S, on(40, 1)), (b * BEAT_S + 0.05, off(40, 1))]
    return sorted(events, key=lambda e: e[0])   # stable: a clock before a note at one time


def beats_of(events, mode, live_follow=False):
    """The beats a tracker in ``mode`` decides: by ``advance`` alone (a file,
    the score planner), or asked by ``onsets`` first as live follow does."""
    tracker = NoteTracker(melody=0, rhythm=1, tempo_bpm=120.0, metre_beats=mode)
    notes, early = [], {}
    for t, msg in events:
        tracker.feed(t, msg)
        if live_follow:
            early.update({n.onset_s: n.beat_from for n in tracker.onsets(t) if not n.is_rest})
        notes += tracker.advance(t)
    notes += tracker.flush(events[-1][0] + 1.0)
    beats = {round(n.onset_s / BEAT_S, 3): n.beat_from for n in notes if n.is_beat}
    if live_follow:
        assert {k: v for k, v in early.items() if v} == {n.onset_s: n.beat_from
                                                        for n in notes if n.is_beat}
    return beats


# On the beat (0, 1, 2, ...) and off it (the "and" of 2, 3), every bar of 4/4.
MELODY = [b + off_ for b in range(0, 32, 4) for off_ in (0.0, 1.0, 2.5, 3.5)]


def test_a_melody_that_never_meets_the_rhythm_part_gets_its_beats_from_the_metre():
    rhythm = [b + 0.25 for b in range(32)]          # every beat's second sixteenth: never together
    never = beats_of(stream(MELODY, rhythm), "never")
    auto = beats_of(stream(MELODY, rhythm), "auto")
    always = beats_of(stream(MELODY, rhythm), "always")
    on_grid = [b for b in MELODY if b == int(b)]
    assert never == {}
    assert set(always) == set(on_grid) and set(always.values()) == {METRE}
    # auto: once 8 notes have shown the parts never meet, every note on the grid
    # (and, before that, while the rhythm part had not played for two beats)
    assert set(auto) <= set(on_grid) and set(auto.values()) == {METRE}
    assert {b for b in on_grid if b >= 8} <= set(auto) and 0.0 in auto


def test_where_the_rhythm_part_meets_the_melody_the_metre_adds_nothing():
    rhythm = [b for b in range(32)] + [b + 2.5 for b in range(0, 32, 4)]
    auto = beats_of(stream(MELODY, rhythm), "auto")
    never = beats_of(stream(MELODY, rhythm), "never")
    assert auto == never and set(auto.values()) == {RHYTHM}
    assert len(auto) == len(MELODY) - 8             # all but the "and" of 4


def test_a_silent_rhythm_part_lets_the_metre_give_the_beats():
    # the rhythm part plays with the melody for 12 beats, then stops
    rhythm = [b for b in MELODY if b < 12]
    auto = beats_of(stream(MELODY, rhythm), "auto")
    assert {b: s for b, s in auto.items() if b < 12} == {b: RHYTHM for b in rhythm}
    silent = sorted(b for b, s in auto.items() if s == METRE)
    # two beats after its last hit (11.5 at 120 bpm), each melody note on the grid
    assert silent and silent[0] >= 12 + 2 and silent == [b for b in MELODY if b >= 14 and b == int(b)]


def test_live_follow_asks_early_and_gets_the_same_beats():
    rhythm = [b + 0.25 for b in range(32)] + [b for b in range(16, 32, 4)]
    for mode in ("auto", "always", "never"):
        assert beats_of(stream(MELODY, rhythm), mode, live_follow=True) == \
            beats_of(stream(MELODY, rhythm), mode)


@pytest.mark.parametrize("meta_first", [True, False])
def test_a_time_signature_starts_its_own_grid(meta_first):
    # 6/8 from clock 12 (an eighth in): the beat is a dotted quarter (36 clocks)
    # from there, whether the meta comes just before its clock or just after
    meta = (12 * CLOCK_S, mido.MetaMessage("time_signature", numerator=6, denominator=8))
    events = [(k * CLOCK_S, CLOCK) for k in range(24 * 12)]
    events = [meta] + events if meta_first else events + [meta]
    melody = [(12 + 36 * k) * CLOCK_S for k in range(7)] + [(30 + 36 * k) * CLOCK_S for k in range(7)]
    for t in melody:
        events += [(t, on(72)), (t + 0.05, off(72))]
    events.sort(key=lambda e: e[0])
    tracker = NoteTracker(melody=0, rhythm=1, tempo_bpm=120.0, metre_beats="always")
    notes = []
    for t, msg in events:
        tracker.feed(t, msg)
        notes += tracker.advance(t)
    beats = sorted(round(n.onset_s / CLOCK_S) for n in notes + tracker.flush(10.0) if n.is_beat)
    assert beats == [12 + 36 * k for k in range(7)]


# --- real music --------------------------------------------------------------


@cache
def planned(path: Path, mode: str, rig_name: str):
    song = load_song(path, config=config(mode))
    segments = segment_notes(song.notes, SegmentParams.from_config(config(mode)).for_notes(song.notes))
    rig = load_rig(rig_name)
    return song, rig, plan_song(segments, rig, MotionParams.from_config(config(mode), None))


def counts(plan) -> tuple[int, int]:
    ictus = sum(1 for p in plan.plans for k in p.keyframes.kinds if k == Kind.BEAT)
    nods = sum(int(np.count_nonzero(p.nod.values > 0)) for p in plan.plans)
    return ictus, nods


def test_the_prelude_gets_its_ictus_and_nods_from_the_metre():
    song_before, _, before = planned(PRELUDE, "never", "adult")
    song, _, after = planned(PRELUDE, "auto", "adult")
    assert counts(before)[0] <= 5 and counts(before)[1] <= 5          # measured: 1 and 1
    ictus, nods = counts(after)
    assert ictus >= 60 and nods >= 30                                 # measured: 70 and 45
    beats = [n for n in song.notes if n.is_beat]
    assert sum(n.beat_from == METRE for n in beats) >= 60
    # each metre beat sits on a quarter note of the file's tempo map
    data = read_midi(PRELUDE)
    quarters = np.array([data.seconds_at(k * data.ticks_per_beat)
                         for k in range(int(data.events[-1].tick / data.ticks_per_beat) + 1)])
    metre = np.array([n.onset_s for n in beats if n.beat_from == METRE])
    assert np.abs(quarters[None, :] - metre[:, None]).min(axis=1).max() <= 0.04
    # the same notes but for their beats
    assert [(n.onset_s, n.pitch) for n in song.notes] == [(n.onset_s, n.pitch)
                                                          for n in song_before.notes]


@pytest.mark.parametrize("rig", RIGS)
def test_the_metres_ictus_is_seen_and_keeps_the_motion_human(rig):
    """Around each new beat (where the motion changed): the stop is seen at
    60 fps, the wrist stays under its speed limit and the arms out of the body."""
    song, r, plan = planned(PRELUDE, "auto", rig)
    tb = np.array([t for p in plan.plans for t, k in zip(p.keyframes.times, p.keyframes.kinds,
                                                         strict=True) if k == Kind.BEAT])
    assert len(tb) >= 60
    grid = (np.floor(tb * 60.0)[:, None] + 0.37 + np.arange(-20, 21)[None, :]) / 60.0
    fk = forward_kinematics(r, solve_pose(r, plan.sample_many(grid.ravel())))
    wrist = fk.positions[:, r.index("r_wrist")].reshape(len(tb), -1, 3)
    v = np.linalg.norm(np.diff(wrist, axis=1), axis=-1) * 60.0       # (beats, 40)
    seen = v[:, 19:22].min(axis=1) < np.maximum(0.02, 0.1 * v[:, 17:19].max(axis=1))
    assert seen.mean() >= 0.95
    assert v.max() <= plan.plans[0].params.wrist_speed_max * 1.02
    assert arm_penetration(r, fk.positions, fk.rotations).max() <= 0.01


def test_pieces_whose_rhythm_part_meets_the_melody_keep_their_beats():
    for piece in ("demo", DATA / "permissive/folk_jig_banish_misfortune_cre.mid"):
        auto = load_song(piece, config=config("auto"))
        never = load_song(piece, config=config("never"))
        assert auto.notes == never.notes
        assert not any(n.beat_from == METRE for n in auto.notes)


def test_a_jig_whose_bar_lines_are_off_by_its_pickup_keeps_its_bass_beats():
    """Banish Misfortune and William and Nancy (abc2midi: bass on each
    dotted-quarter beat, a chord two eighths later) begin with a one-eighth
    pickup written at tick 0, so the file's 6/8 bars start an eighth early:
    the bass meets 1 of the melody's 88 (Banish) notes on the file's metre
    beats and 61-68 % of those between. It is the melody's metre that is off,
    not the bass: the notes the bass meets last longer (0.37-0.41 s to the
    next onset, against 0.25-0.28 s on the file's beats), so the off-beat
    rule (an accompaniment that never meets the melody on the beats) does not
    fire and the beats stay on the bass, where the melody's long notes start."""
    for name in ("folk_jig_banish_misfortune_cre", "folk_english_william_and_nancy_magenta"):
        song = load_song(DATA / f"permissive/{name}.mid", config=config("auto"))
        eighth = 2 * song.notes[0].sixteenth_s
        jig = [n for n in song.notes if n.is_beat and 1.0 < n.onset_s < 70.0]
        phase = [round(n.onset_s / eighth) % 3 for n in jig]    # 0: the file's metre beats
        # measured: Banish 92 of 92, William and Nancy 70 of 82 (its later tunes
        # in the medley have other pickups)
        assert len(jig) > 60 and phase.count(1) >= 0.8 * len(jig), (name, phase.count(1), len(jig))
        assert all(n.beat_from == RHYTHM for n in jig)


def test_the_band_files_drumless_intro_gets_beats_from_the_metre():
    song = load_song(BAND, config=config("auto"))
    metre = [n.onset_s for n in song.notes if n.beat_from == METRE]
    assert metre and max(metre) < 30.0                       # measured: 11, 1.8-24.8 s
    assert sum(n.beat_from == RHYTHM for n in song.notes) >= 400    # the drums' own: 404


def test_a_file_played_live_gets_the_beats_it_gets_offline():
    """The in-process file source's schedule (Start, MIDI clock, the file's
    tempo and metre) into the tracker a live run makes: the offline beats."""
    data = read_midi(resolve_path(PRELUDE))
    pick = pick_channels(data)
    tracker = tracker_from_config(config("auto"), pick.melody, pick.rhythm)
    notes = []
    schedule = file_schedule(data)
    for t, msg in schedule:
        tracker.feed(t, msg)
        notes += tracker.advance(t)
    notes += tracker.flush(schedule[-1][0])
    live = [n for n in notes if n.is_beat]
    offline = [n for n in load_song(PRELUDE, config=config("auto")).notes if n.is_beat]
    assert len(live) == len(offline)
    assert all(abs(a.onset_s - b.onset_s) < 0.01 and a.beat_from == b.beat_from
               for a, b in zip(live, offline, strict=True))
