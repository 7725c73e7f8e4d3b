"""The face layer (live/motion/face.py) on real pieces, and over VMC
(live/output/blend.py) decoded from real UDP datagrams by python-osc."""
from __future__ import annotations

import dataclasses
import math
import socket

import numpy as np
import pytest
from pythonosc.osc_packet import OscPacket

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.motion import face
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.output.blend import FaceLayout, face_messages, with_face
from live.output.sink import Frame
from live.output.sinks import VmcSink
from live.runtime.band import PerformerSetup, build_performers
from tests.support.motion_support import config, song

PIECES = ["demo", "folk", "reel", "drums"]   # tests/support/motion_support.py's real pieces
FPS = 60.0


def _track(piece, rig="adult", **overrides):
    s, segs = song(piece)
    params = MotionParams.from_config(config()).with_overrides(**overrides)
    plan = plan_song(segs, load_rig(rig), params)
    return s, plan, face.track_of(segs, plan.plans, seed=params.variation_seed)


def _revoiced(notes, velocity):
    return tuple(n if n.is_rest else dataclasses.replace(n, intensity=velocity) for n in notes)


@pytest.mark.parametrize("piece", PIECES)
def test_blinks_shut_fully_at_human_rates(piece):
    s, _, track = _track(piece)
    t0, t1 = s.notes[0].onset_s, s.notes[-1].end_s
    times = np.arange(t0, t1, 1.0 / FPS)
    w = np.array([face.blink_at(track, t) for t in times])
    shut = np.flatnonzero(np.diff((w >= 1.0).astype(int)) == 1)   # a 60 fps frame sees each shut
    per_min = len(shut) / (t1 - t0) * 60.0
    assert 6.0 <= per_min <= 30.0, per_min
    assert len(shut) == len(face.blink_starts(track, t0 + 1.0 / FPS, t1))
    gaps = np.diff(face.blink_starts(track, t0, t1))
    assert gaps.min() > 0.5 and gaps.max() < 15.0 and gaps.std() > 0.8, (gaps.min(), gaps.max())
    assert np.median(gaps) < 8.0
    # the same seed blinks alike, another differently
    again = face.track_of(*_segs_and_plans(piece), seed=0)
    assert face.blink_starts(again, t0, t1) == face.blink_starts(track, t0, t1)
    other = dataclasses.replace(track, seed=1)
    assert face.blink_starts(other, t0, t1) != face.blink_starts(track, t0, t1)


def _segs_and_plans(piece):
    _, segs = song(piece)
    return segs, plan_song(segs, load_rig("adult"), MotionParams.from_config(config())).plans


def test_a_blink_is_eased_over_100_to_150_ms():
    u = np.arange(0.0, 0.3, 0.001)
    w = np.array([face.blink_shape(x) for x in u])
    closed = u[w > 0.0]
    assert 0.1 <= closed[-1] - closed[0] + 0.001 <= 0.15
    assert w.max() == 1.0 and np.all(np.abs(np.diff(w)) < 0.06)     # eased: no jump in a ms
    assert np.argmax(w) * 0.001 > 0.03                                 # closes, not snaps shut


def test_fewer_blinks_in_intense_passages_and_one_at_each_phrase_end():
    s, plan, track = _track("demo")
    for p in track.phrases:
        if p.end_s - p.start_s >= face.PHRASE_BLINK_MIN_S:
            b = p.end_s + face.PHRASE_BLINK_DELAY_S
            assert face.blink_at(track, b + face.CLOSE_S + 0.01) == 1.0
    calm = dataclasses.replace(track, phrases=tuple(dataclasses.replace(p, energy=0.0) for p in track.phrases))
    hot = dataclasses.replace(track, phrases=tuple(dataclasses.replace(p, energy=1.0) for p in track.phrases))
    t0, t1 = s.notes[0].onset_s, s.notes[-1].end_s
    assert len(face.blink_starts(hot, t0, t1)) < len(face.blink_starts(calm, t0, t1))
    off = face.track_of(*_segs_and_plans("demo"))
    off = dataclasses.replace(off, phrases=tuple(dataclasses.replace(p, blinks=0.0) for p in off.phrases))
    assert face.blink_starts(off, t0, t1) == []


@pytest.mark.parametrize("rig", ["adult", "child"])
def test_the_eyes_move_within_plausible_angles_and_glance_at_the_hand(rig):
    s, plan, track = _track("demo", rig)
    eye = face.eye_point(load_rig(rig))
    times = np.arange(s.notes[0].onset_s, s.notes[-1].end_s, 1.0 / FPS)
    hand = lambda t: plan.sample_rows(t)[0]   # noqa: E731
    f = face.face_many(track, times, hand, eye, plan.still())
    yaw, pitch = np.degrees(f[:, 4]), np.degrees(f[:, 5])
    assert np.ptp(yaw) > 4.0 and np.ptp(pitch) > 3.0
    assert np.abs(yaw).max() <= 25.0 and pitch.min() >= -20.0 and pitch.max() <= 15.0
    # saccades: fast (over a degree a frame somewhere), then still (most frames under 0.1 deg)
    step = np.hypot(np.diff(yaw), np.diff(pitch))
    assert step.max() > 1.0 and np.median(step) < 0.1
    # at a phrase start the eyes look down toward the hand, more than fixations ever do
    glances = [p.start_s + 0.3 for p in track.phrases if p.end_s - p.start_s >= face.GLANCE_MIN_S]
    looks = np.array([face.face_at(track, t, hand, eye).pitch for t in glances])
    assert np.median(np.degrees(looks)) < -5.0
    still = face.face_many(dataclasses.replace(track, phrases=tuple(
        dataclasses.replace(p, gaze=0.0) for p in track.phrases)), times[:200])
    assert not still[:, 4:6].any()


def test_expressions_follow_the_dynamics():
    notes = song("demo")[0].notes
    ff = _face_of(_revoiced(notes, 112))
    pp = _face_of(_revoiced(notes, 35))
    assert ff[:, 1].max() > 0.2 and ff[:, 1].max() <= face.JOY_MAX + 1e-9      # loud (D major): Joy
    assert pp[:, 1].max() < 0.02                                                # soft: none
    assert ff[:, 1].mean() > 5 * pp[:, 1].mean()
    # the same melody in minor, soft: Sorrow, and loud: no Sorrow
    minor = tuple(n if n.is_rest else dataclasses.replace(n, pitch=n.pitch - 1 if n.pitch % 12 in (6, 11) else n.pitch)
                  for n in notes)          # D major -> D minor: F# -> F, B -> Bb
    assert _face_of(_revoiced(minor, 35))[:, 3].max() > 0.15
    assert _face_of(_revoiced(minor, 112))[:, 3].max() < 0.02
    # eased: no jump between frames; off at motion.expressions 0
    assert np.abs(np.diff(ff[:, 1:4], axis=0)).max() < 0.02
    assert not _face_of(_revoiced(notes, 112), expressions=0.0)[:, 1:4].any()


def _face_of(notes, **overrides):
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams
    segs = segment_notes(notes, SegmentParams.from_config(config()).for_notes(notes))
    params = MotionParams.from_config(config()).with_overrides(**overrides)
    plan = plan_song(segs, load_rig("adult"), params)
    track = face.track_of(segs, plan.plans)
    return face.face_many(track, np.arange(notes[0].onset_s, notes[-1].end_s + 4.0, 1.0 / FPS))


def test_the_breath_runs_on_in_music_and_silence_at_12_to_20_a_minute():
    s, plan, track = _track("demo")
    t0, t1 = s.notes[0].onset_s, s.notes[-1].end_s + 20.0
    times = np.arange(t0, t1, 1.0 / FPS)
    b = face.face_many(track, times, still=plan.still())[:, 6]
    assert np.abs(np.diff(b)).max() < 0.03                   # continuous
    peaks = np.flatnonzero((b[1:-1] > b[:-2]) & (b[1:-1] >= b[2:]) & (b[1:-1] > 0.3)) + 1
    per_min = len(peaks) / (times[-1] - times[0]) * 60.0
    assert 12.0 <= per_min <= 20.0, per_min
    quiet = times > s.notes[-1].end_s + 8.0                   # in the silence after: still breathing
    assert np.ptp(b[quiet]) > 0.8
    calm = face.track_of(*_segs_and_plans("demo"))
    p = calm.phrases[0]
    assert face.BREATH_BPM[0] / 60 <= p.rate_hz <= face.BREATH_BPM[1] / 60


def _bundles(data):
    packet = OscPacket(data)
    return [m.message for m in packet.messages]


@pytest.mark.parametrize("names,blink,joy", [("vrm0", "Blink", "Joy"), ("vrm1", "blink", "happy")])
def test_blend_values_go_before_apply_in_one_bundle_over_udp(names, blink, joy):
    rig = load_rig("adult")
    recv = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    recv.bind(("127.0.0.1", 0))
    recv.settimeout(2.0)
    sink = VmcSink(rig, "127.0.0.1", recv.getsockname()[1], blendshapes=names, look_blendshapes=True)
    from live.body.rig import Pose
    pose = Pose(np.asarray(rig.offsets[0]), np.tile([0.0, 0.0, 0.0, 1.0], (len(rig), 1)))
    f = face.Face(blink=1.0, joy=0.3, yaw=math.radians(10), pitch=math.radians(-5), breath=0.5)
    with sink:
        for datagram in sink.prepare(Frame(pose, 1.0, 1.0, f)):
            sink._send(datagram)
        got = []
        while True:
            data = recv.recv(65536)
            got.append(data)
            if data.endswith(b"/VMC/Ext/Blend/Apply\x00\x00\x00\x00,\x00\x00\x00"):
                break
    recv.close()
    assert all(d.startswith(b"#bundle") and len(d) <= 1200 for d in got)
    last = _bundles(got[-1])
    addrs = [m.address for m in last]
    assert addrs[-1] == "/VMC/Ext/Blend/Apply" and addrs.count("/VMC/Ext/Blend/Apply") == 1
    vals = {m.params[0]: m.params[1] for m in last if m.address == "/VMC/Ext/Blend/Val"}
    assert vals[blink] == 1.0 and abs(vals[joy] - 0.3) < 1e-6
    left, right, down = ("LookLeft", "LookRight", "LookDown") if names == "vrm0" else (
        "lookLeft", "lookRight", "lookDown")
    assert vals[left] > 0.3 and vals[right] == 0.0 and vals[down] > 0.1
    assert vals["A" if names == "vrm0" else "aa"] == 0.0                       # mouth closed
    every = [m for d in got for m in _bundles(d)]
    bones = {m.params[0]: m.params[1:] for m in every if m.address == "/VMC/Ext/Bone/Pos"}
    for eye in ("LeftEye", "RightEye"):
        px, py, pz, qx, qy, qz, qw = bones[eye]
        assert abs(px) > 0.01 and py > 0.02 and pz > 0.02                       # never zeros
        assert 9.0 < math.degrees(2 * math.asin(math.hypot(qx, qy, qz))) < 12.0
    assert {"Chest", "LeftShoulder", "RightShoulder"} <= set(bones)
    assert all(m.address != "/VMC/Ext/Blend/Apply" for d in got[:-1] for m in _bundles(d))


def test_a_small_bundle_limit_keeps_the_values_with_apply():
    rig = load_rig("adult")
    from live.output.vmc import encode_frame
    body = encode_frame(__import__("live.output.vmc", fromlist=["VmcLayout"]).VmcLayout.for_rig(rig),
                        rig.offsets[0], np.tile([0.0, 0.0, 0.0, 1.0], (len(rig), 1)), 0.0,
                        bundle_limit=600)
    msgs = face_messages(FaceLayout.for_rig(rig), face.Face(blink=0.5))
    out = with_face(body, msgs, True, 600)
    last = [m.address for m in _bundles(out[-1])]
    assert last[-1] == "/VMC/Ext/Blend/Apply" and last.count("/VMC/Ext/Blend/Val") == 12
    unbundled = with_face([m for d in body for m in [d]], msgs, False)
    assert unbundled[-1].startswith(b"/VMC/Ext/Blend/Apply")


def test_the_live_performer_shows_the_offline_face(tmp_path):
    from live.midi.song import load_song
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams
    from tests.support.demo_piece import BPM, PIECE_S, first_bars
    path = first_bars(tmp_path)
    cfg = load_config()
    s = load_song(path, melody=1, rhythm=2, config=cfg)
    params = SegmentParams.from_config(cfg).for_notes(s.notes)
    cfg["segment"]["rho_ref"] = params.rho_ref
    segs = segment_notes(s.notes, params)
    motion = MotionParams.from_config(cfg)
    offline_plan = plan_song(segs, load_rig("adult"), motion)
    offline = face.track_of(segs, offline_plan.plans, seed=motion.variation_seed)
    perf = build_performers(cfg, PerformerSetup(melody=1, rhythm=2), None, PIECE_S + 2.0, BPM)[0]
    start = 100.0
    live = []
    times = np.arange(0.5, s.notes[-1].onset_s, 1.0 / FPS)
    k = 0
    for t, message in schedule(read_midi(path)):
        now = start + t
        perf.feed(now, message)
        perf.advance(now)
        while k < len(times) and times[k] + start < now - perf.lookahead_s:   # frames as they fall due
            live.append(perf.face_at(times[k] + start))
            k += 1
    perf.finish(now + 1.0)
    live += [perf.face_at(t + start) for t in times[k:]]
    got = np.array([[f.blink, f.joy, f.fun, f.sorrow] for f in live])
    want = face.face_many(offline, times)[:, :4]
    # the live plan is the offline one to rounding (test_live_equals_offline: 3 mm), its
    # phrases to a fraction of a millisecond: a blink's edge moves by as much
    assert np.abs(got - want).max() < 0.02, np.abs(got - want).max(axis=0)
    live_starts = face.blink_starts(perf.face, start + 0.5, start + times[-1])
    offline_starts = face.blink_starts(offline, 0.5, times[-1])
    assert len(live_starts) == len(offline_starts) > 0
    assert np.abs(np.array(live_starts) - start - np.array(offline_starts)).max() < 0.001
    assert got[:, 0].max() == 1.0
