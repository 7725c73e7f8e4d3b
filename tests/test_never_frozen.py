"""Never frozen while music plays, live too, and a quiet idle when nothing
plays (docs/MOTION.md "Never frozen"): the live lead by another part in front
of the tracker (live/midi/lead.py LiveLead), the band file replayed through
the in-process performers against offline's ``followed``, and the idle's
breath and weight shift (live/motion/idle.py) on every rig: it moves by
millimetres, never by more than 2 cm, never drifts, and joins the motion
without a jump."""
from __future__ import annotations

from dataclasses import replace
from functools import cache

import mido
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.ik import solve_pose
from live.body.rig import forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.file_player import schedule
from live.midi.lead import Followed, LiveLead
from live.midi.smf import read_midi
from live.midi.song import load_song
from live.motion.idle import BREATH_S, IN_S, SHIFT_S, idle_at, moving_spans
from live.motion.motion_plan import MotionPlan
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.motion.timeline import Extremes
from live.runtime.band import PerformerSetup, build_performers
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.motion_support import PIECES, RIGS, planned

BAND = PIECES["drums"]        # the band file: its melody (channel 2) rests 17.8-172.8 s
START_S = 100.0               # the simulated clock's reading at the file's start
FPS = 60.0


def on(ch: int, note: int) -> mido.Message:
    return mido.Message("note_on", channel=ch, note=note, velocity=80)


def off(ch: int, note: int) -> mido.Message:
    return mido.Message("note_off", channel=ch, note=note)


def band_events(melody_back_s: float = 9.9, part: int = 1, pitch: int = 48,
                part_until_s: float = 12.0) -> list[tuple[float, mido.Message]]:
    """A melody (channel 1) for a second, then silent until ``melody_back_s``;
    ``part`` plays detached notes every 0.5 s, drums every 0.25 s."""
    events = [(0.0, on(0, 72)), (1.0, off(0, 72))]
    events += [(k * 0.5, on(part, pitch + k % 3)) for k in range(int(part_until_s * 2))]
    events += [(k * 0.5 + 0.2, off(part, pitch + k % 3)) for k in range(int(part_until_s * 2))]
    events += [(k * 0.25, on(9, 36)) for k in range(int(part_until_s * 4))]
    events += [(melody_back_s, on(0, 74)), (melody_back_s + 0.5, off(0, 74))]
    return sorted(events, key=lambda e: e[0])


def fed(lead: LiveLead, events, until_s: float | None = None):
    out = []
    for t, msg in events:
        out += lead.feed(t, msg)
    if until_s is not None:
        out += lead.advance(until_s)
    return out


def copies(out, melody: int = 0, pitches=range(40, 60)):
    """The led part's messages handed to the tracker as the melody's."""
    return [(t, m) for t, m in out if m.channel == melody and m.note in pitches]


# --- the live lead -------------------------------------------------------------------


def test_another_part_leads_after_the_gap_and_the_melody_takes_over_at_once():
    lead = LiveLead(melody=0, gap_s=4.0)
    out = fed(lead, band_events())
    led = copies(out)
    ons = [t for t, m in led if m.type == "note_on"]
    # silent from 1 s: the part's first onset after 1 + 4 s leads, its last before 9.9 s
    assert ons[0] == pytest.approx(5.5) and ons[-1] == pytest.approx(9.5)
    assert lead.followed(12.0) == (Followed(5.5, 9.9, 2),)       # the drums do not lead
    assert lead.leader is None
    # every message still reaches the tracker as it came, in time order
    originals = [m for _, m in out if not (m.channel == 0 and m.note in range(40, 60))]
    assert len(originals) == len(band_events())
    assert all(a[0] <= b[0] for a, b in zip(out, out[1:], strict=False))


def test_the_led_part_plays_legato_and_hands_its_note_offs_over_when_it_pauses():
    lead = LiveLead(melody=0, gap_s=4.0)
    events = [e for e in band_events(melody_back_s=30.0, part_until_s=8.0) if e[0] < 20.0]
    out = fed(lead, events)
    led = copies(out)
    assert led and all(m.type == "note_on" for _, m in led)   # no rest between its detached notes
    later = lead.advance(9.0)                                  # 1.3 s after its last note-off
    assert [m.type for _, m in later] == ["note_off"] and later[0][0] == pytest.approx(7.7)
    lead.advance(12.0)                                         # paused for the gap: the lead ends
    assert lead.followed(12.0) == (Followed(5.5, 11.5, 2),)


def test_the_highest_part_leads_and_a_much_higher_one_takes_over():
    lead = LiveLead(melody=0, gap_s=4.0)
    events = band_events(melody_back_s=20.0, part_until_s=20.0)
    events += [(10.0 + k * 0.5, on(4, 50)) for k in range(10)]          # a little higher: no
    events += [(12.0 + k * 0.5, on(5, 70)) for k in range(12)]          # a fourth and more: yes
    lead.feed(0.0, on(0, 72))
    fed(lead, sorted(events[1:], key=lambda e: e[0]))
    channels = [f.channel for f in lead.followed(20.0)]
    assert channels == [2, 6]


def test_no_gap_no_lead():
    lead = LiveLead(melody=0, gap_s=0.0)
    assert not copies(fed(lead, band_events(), 12.0)) and lead.followed(12.0) == ()


@cache
def band_replay(follow: str, until_s: float = 1e9):
    """The band file fed to the performer ``run`` builds, message by message on
    a simulated clock, advanced every frame; the right hand's planned world
    position sampled at each frame on the render clock."""
    config = load_config()
    config["live"] = {**config["live"], "follow": follow}
    lookahead = 4.0 if follow == "score" else 0.1
    data = read_midi(BAND)
    perf = build_performers(config, PerformerSetup(vmc=None), data, lookahead, None)[0]
    messages = [m for m in schedule(data) if m[0] <= until_s]
    end = messages[-1][0]
    i, finished, hand = 0, False, []
    frames = np.arange(0.0, end + lookahead + 2.0, 1.0 / FPS)
    for t in frames:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(START_S + messages[i][0], messages[i][1])
            i += 1
        if i == len(messages) and t > end + 0.05 and not finished:
            perf.finish(START_S + t)
            finished = True
        else:
            perf.advance(START_S + t)
        plan, render = perf.plan, START_S + t - lookahead
        x, y, z = plan.right.sample_one(render)
        if plan.lift is not None:
            y += plan.lift.sample_one(render)
        idle = idle_at(plan.still(), render, *plan.idle)
        if idle is not None:
            y, z = y + idle[0], z + idle[1]
        hand.append((x, y, z))
    return frames - lookahead, np.array(hand), perf.followed, end


def longest_still_s(times, hand, a: float, b: float) -> float:
    step = np.linalg.norm(np.diff(hand, axis=0), axis=1)
    still = (step < 1e-5) & (times[1:] >= a) & (times[1:] <= b)
    best = run = 0
    for s in still:
        run = run + 1 if s else 0
        best = max(best, run)
    return best / FPS


def covered(windows, offset: float = 0.0) -> np.ndarray:
    grid = np.arange(0.0, 300.0, 0.1)
    mask = np.zeros(len(grid), bool)
    for w in windows:
        mask |= (grid >= w.start_s - offset) & (grid < w.end_s - offset)
    return mask


def test_the_band_file_live_is_led_where_offline_is_and_the_hand_never_stops():
    times, hand, followed, end = band_replay("score")
    offline = load_song(BAND, config=load_config()).followed
    live, off_mask = covered(followed, START_S), covered(offline)
    # live leads start gap_s into each silence (offline at its first note)
    assert (live & off_mask).sum() >= 0.85 * off_mask.sum(), (followed, offline)
    assert (live & ~off_mask).sum() <= 0.03 * live.sum()
    assert {12, 15} <= {f.channel for f in followed}
    # from the first note to the last the right hand is never still for 2 s
    assert longest_still_s(times, hand, 1.8, end) < 2.0


def test_the_band_file_followed_live_at_a_tenth_of_a_second():
    times, hand, followed, end = band_replay("live", until_s=60.0)
    assert [f.channel for f in followed] == [3, 7, 11, 12]
    assert followed[0].start_s - START_S == pytest.approx(21.8, abs=0.2)
    # the reactive hand holds between far-apart notes (it cannot know the next one)
    assert longest_still_s(times, hand, 1.8, end) < 2.5


# --- the idle ------------------------------------------------------------------------


def pose_points(rig, targets):
    """Where the solved pose puts the top of the head, the neck, a shoulder and the wrists."""
    fk = forward_kinematics(rig, solve_pose(rig, targets))
    k = rig.index("skullbase")
    top = Rotation.from_quat(fk.rotations[:, k]).apply(np.asarray(rig.end_sites[k]))
    return {"head": fk.positions[:, k] + top, "neck": fk.positions[:, k],
            "r_shoulder": fk.positions[:, rig.index("r_shoulder")],
            "r_wrist": fk.positions[:, rig.index("r_wrist")],
            "l_wrist": fk.positions[:, rig.index("l_wrist")]}


@pytest.mark.parametrize("rig", RIGS)
def test_after_the_music_the_body_breathes_and_shifts_its_weight(rig):
    p = planned("demo", rig)
    g0 = p.plan.still().body[0][-1]             # the last ease back to the ready pose is over
    assert p.song.notes[-1].end_s < g0 < p.song.notes[-1].end_s + 3.0
    ready = pose_points(p.rig, p.plan.sample_many(np.array([g0])))
    long = pose_points(p.rig, p.plan.sample_many(g0 + IN_S + np.arange(0.0, 20.0, 1.0 / FPS)))
    for name, path in long.items():
        reach = np.linalg.norm(path - ready[name], axis=1).max()
        assert 0.002 < reach < 0.02, (name, reach)       # millimetres, never a statue, under 2 cm
    for name in ("r_wrist", "l_wrist"):
        assert np.linalg.norm(long[name] - ready[name], axis=1).max() > 0.005
    # no drift: 20 s is whole breaths and weight shifts, so the body is back where it was
    assert 20.0 % BREATH_S == 0.0 and 20.0 % SHIFT_S == 0.0
    later = pose_points(p.rig, p.plan.sample_many(g0 + IN_S + 20.0 + np.arange(0.0, 20.0, 1.0 / FPS)))
    for name in long:
        assert np.abs(later[name] - long[name]).max() < 1e-9
    # hands in front of the body
    assert (long["r_wrist"][:, 2] > long["r_shoulder"][:, 2] + 0.1).all()
    # eased in: no jump at 1 ms steps from the music's end into the idle
    fine = pose_points(p.rig, p.plan.sample_many(np.arange(g0 - 1.0, g0 + 3.0, 0.001)))
    for name, path in fine.items():
        assert np.linalg.norm(np.diff(path, axis=0), axis=1).max() < 0.002, name


def with_silence(notes, after: int, silence_s: float):
    return tuple(n if k <= after else replace(n, onset_s=n.onset_s + silence_s)
                 for k, n in enumerate(notes))


def test_a_long_silence_idles_and_the_idle_is_gone_by_the_next_first_keyframe():
    p = planned("demo")
    params = SegmentParams.from_config(load_config())
    first = segment_notes(p.song.notes, params.for_notes(p.song.notes))[2]
    notes = with_silence(p.song.notes, first.end - 1, 8.0)
    segments = segment_notes(notes, params.for_notes(notes))
    plan = plan_song(segments, p.rig, p.params)
    g0s, g1s = plan.still().body
    inner = [(a, b) for a, b in zip(g0s, g1s, strict=True) if b < np.inf and b - a > 4.0]
    assert len(inner) == 1, (g0s, g1s)
    a, b = inner[0]
    during = plan.idle_many(np.arange(a, b, 0.1))
    assert np.abs(during[:, 0]).max() > 0.004                   # the wrists rise with the breath
    nxt = next(s for s in plan.plans if s.keyframes.times[0] > b)
    key = nxt.keyframes.times[0]
    assert np.all(plan.idle_many(np.array([key]))[0, :3] == 0.0)    # the breath is over
    # the weight shift may still be easing out, but the hands hold still in the world
    at_key = pose_points(p.rig, plan.sample_many(np.array([key])))["r_wrist"][0]
    assert np.abs(at_key - nxt.keyframes.points[0]).max() < 1e-9
    # no jump where the next part sets off while the idle eases out
    t = np.arange(b - 0.5, nxt.keyframes.times[0] + 0.2, 0.001)
    path = pose_points(p.rig, plan.sample_many(t))
    for name, q in path.items():
        assert np.linalg.norm(np.diff(q, axis=0), axis=1).max() < 0.005, name


def test_idle_zero_stands_still_and_the_frame_path_matches_the_offline_one():
    p = planned("demo")
    g0 = p.plan.still().body[0][-1]
    times = g0 + np.arange(0.0, 12.0, 0.37)
    many = p.plan.sample_many(times)
    for k, t in enumerate(times):
        one = p.plan.sample(float(t))
        assert np.abs(one.right_wrist - many.right_wrist[k]).max() < 1e-12
        assert np.abs(one.torso - many.torso[k]).max() < 1e-12
        assert np.abs(one.head - many.head[k]).max() < 1e-12
    still = plan_song(p.segments, p.rig, p.params.with_overrides(idle=0.0))
    idle = still.sample_many(times)
    assert np.abs(idle.right_wrist - idle.right_wrist[0]).max() == 0.0


def test_live_the_body_idles_from_the_first_advance_and_rests_still_when_stopped():
    config = load_config()
    perf = build_performers(config, PerformerSetup(vmc=None), None, 0.5, None)[0]
    ready = perf.plan.sample(200.0)
    shown = perf.pose_at(200.0)          # the frame before the music: fingers relaxed, weight left
    assert perf.plan.idle_from == np.inf                         # nothing yet: the ready pose
    perf.advance(START_S)
    assert np.array_equal(perf.plan.sample(START_S).right_wrist, ready.right_wrist)
    moved = [np.abs(perf.plan.sample(START_S + t).right_wrist - ready.right_wrist).max()
             for t in np.arange(IN_S, IN_S + 8.0, 0.25)]
    assert 0.002 < max(moved) < 0.02
    rest = perf.rest_pose()
    # the ready pose's arms, and the fingers and legs as the frame before the music had them
    arms = [perf.rig.index(f"{s}_{j}") for s in "lr" for j in ("shoulder", "elbow", "wrist")]
    assert np.array_equal(rest.rotations[arms], solve_pose(perf.rig, ready).rotations[arms])
    assert np.array_equal(rest.rotations, shown.rotations)
    assert np.array_equal(rest.root_position, shown.root_position)


def test_the_idle_is_the_same_live_and_offline(tmp_path):
    """Live equals offline across a silence and after the end: the idle's
    phases count from each still stretch's start, not from the clock."""
    config = load_config()
    rig = load_rig("adult")
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    pitches = [67, 69, 71, 72, 74, 72, 71, 69]
    for k, pitch in enumerate(pitches * 2):
        rest = 480 * 14 if k == len(pitches) else 0      # 7 s of silence at 120 bpm
        track.append(mido.Message("note_on", note=pitch, velocity=80, time=rest))
        track.append(mido.Message("note_off", note=pitch, velocity=0, time=240))
    path = tmp_path / "silence.mid"
    mid.save(path)
    song = load_song(path, config=config)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    config["segment"]["rho_ref"] = params.rho_ref
    offline = plan_song(segment_notes(song.notes, params), rig, MotionParams.from_config(config))
    # beats from MIDI clock, as offline takes them from the metre for this one-part file
    setup = PerformerSetup(melody=1, rhythm="clock", vmc=None)
    perf = build_performers(config, setup, None, 30.0, None)[0]
    for t, message in schedule(read_midi(path)):
        perf.feed(START_S + t, message)
        perf.advance(START_S + t)
    perf.finish(START_S + song.duration_s + 1.0)
    times = np.arange(0.0, song.duration_s + 20.0, 1.0 / FPS)
    assert np.abs(offline.idle_many(times)).max() > 0.004          # it idles, in the silence too
    off, live = offline.idle_many(times), perf.plan.idle_many(times + START_S)
    # the breath, everywhere: in the 7 s silence it starts where the hand has
    # settled to its low rest, a moment the notes set, and the file player
    # sends each note 0.4 ms late (min_gap_s after the clock's), so its phase
    # there is that much later live (measured 5e-6); after the end it is exact
    assert np.abs(off[:, :3] - live[:, :3]).max() < 2e-5
    # the weight shift once the music is over (in the music the online segmenter
    # cuts this file a little differently, so head and torso wait differently)
    after = times > song.notes[-1].end_s + 3.0
    assert np.abs(off[after] - live[after]).max() < 1e-9
    w = np.linalg.norm(offline.world_right(times) - perf.plan.world_right(times + START_S), axis=1)
    assert w[after].max() < 1e-9 and w.max() < 0.003


def test_an_empty_plan_before_its_origin_is_the_ready_pose():
    rig = load_rig("child")
    plan = MotionPlan.empty(rig, MotionParams(), idle_from=5.0)
    ready = plan.sample(0.0)
    assert np.array_equal(plan.sample(4.99).right_wrist, ready.right_wrist)
    assert not np.array_equal(plan.sample(5.0 + IN_S + 2.0).right_wrist, ready.right_wrist)


# --- the daemon: it streams the idle, and its stats say who led when ----------------------


def silence_then_band(path, quiet_s: float = 4.0):
    """Nothing for ``quiet_s``; then a melody (channel 1) for 2 s, silent 6 s
    while channel 2 plays on with the drums, and back for 2 s."""
    mid = mido.MidiFile(ticks_per_beat=480)                 # 120 bpm: 960 ticks a second
    events = []
    for k in range(8):
        for at in (quiet_s + k * 0.25, quiet_s + 8.0 + k * 0.25):
            events += [(at, on(0, 72 + k % 4)), (at + 0.2, off(0, 72 + k % 4))]
    for k in range(20):
        at = quiet_s + k * 0.5
        events += [(at, on(1, 55 + k % 3)), (at + 0.3, off(1, 55 + k % 3)),
                   (at, on(9, 36)), (at + 0.1, off(9, 36))]
    track = mido.MidiTrack()
    mid.tracks.append(track)
    now = 0
    for at, msg in sorted(events, key=lambda e: e[0]):
        tick = round(at * 960)
        track.append(msg.copy(time=tick - now))
        now = tick
    mid.save(path)
    return path


@pytest.mark.realtime
def test_the_daemon_streams_the_idle_and_reports_who_led(tmp_path):
    from live.runtime.daemon import Daemon, RunOptions
    from tests.support.oscwire import UdpRecorder, vmc_frames
    path = silence_then_band(tmp_path / "band.mid")
    with UdpRecorder() as vmc:
        options = RunOptions(source=str(path), lookahead_s=0.5, control=None,
                             setup=PerformerSetup(vmc=("127.0.0.1", vmc.port)))
        daemon = Daemon(options, status=lambda line: None).start()
        try:
            assert daemon.wait(60.0), "the file never played out"
        finally:
            daemon.close()
        frames = vmc_frames(vmc.datagrams)
    doc = daemon.stats.summary
    led = doc["performers"][0]["followed"]
    assert [f["channel"] for f in led] == [2], led
    # the melody is silent from 6 s (file time): channel 2 leads from its first note
    # over 4 s later until the melody's return at 12 s
    assert 9.5 <= led[0]["start_s"] <= 11.0 and 11.5 <= led[0]["end_s"] <= 13.0, led
    rig = load_rig("adult")
    spine = rig.unity_bones[rig.index("vl5")]
    first = frames[0][0]
    quiet = [np.array(args[4:8]) for t, messages in frames if t - first < 3.0
             for address, _, args in messages
             if address == "/VMC/Ext/Bone/Pos" and args[0] == spine]
    assert len(quiet) > 100                                   # frames stream while nothing plays
    angles = np.degrees(2 * np.arcsin(np.linalg.norm(np.array(quiet)[:, :3], axis=1)))
    assert 0.2 < angles.max() < 3.0, angles.max()             # the weight shifts by a degree or so
    assert np.abs(np.diff(angles)).max() < 0.05               # and smoothly


@pytest.mark.parametrize("rig", RIGS)
def test_where_each_part_moves_is_worked_out_once_and_as_the_arrays_say(rig):
    """The stillness is asked of every part at each live re-plan; each part
    keeps where it moves (``moving``). Those spans must be what its arrays
    say (a piece that goes somewhere, an ease between different extremes),
    clipped at the next part's start, on a planned song."""
    plan = planned("demo", rig).plan
    lines = [plan.right, plan.left, plan.nod, plan.sway]
    checked = 0
    for line in lines:
        for k, part in enumerate(line.parts):
            until = line.starts[k + 1] if k + 1 < len(line.parts) else np.inf
            if isinstance(part, Extremes):
                moves = np.abs(np.diff(part.values)) > 1e-9
                a, b = part.times[:-1][moves], part.times[1:][moves]
            else:
                moves = np.any(np.abs(part.ctrl - part.ctrl[:, :1]) > 1e-9, axis=(1, 2))
                a = part.t0[moves]
                b = a + part.dur[moves]
            b = np.minimum(b, until)
            expected = list(zip(a[b > a].tolist(), b[b > a].tolist(), strict=True))
            assert moving_spans(part, until) == expected
            assert part.moving() is part.moving()        # once
            checked += len(expected)
    assert checked > 100
