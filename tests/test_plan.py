"""docs/DESIGN.md §4.8's acceptance properties, on real pieces (the demo, folk tunes, a
band piece with drums) and every rig size, checked on the SOLVED pose through
forward kinematics, plus the planner's own contracts (live = offline, no jumps,
the ready pose outside segments, per-segment params)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.motion.durations import longer
from live.motion.keyframes import Kind
from live.motion.motion_plan import MotionPlan, MotionState
from live.motion.params import MotionParams
from live.motion.planner import plan_segment, plan_song
from live.motion.reach import body_frame
from live.motion.trajectory import turn_angle
from tests.support.motion_support import LEFT_OWN, PIECES, RIGS, planned, song, speeds

HIGH_FPS = 240.0
CASES = [(p, r) for p in PIECES for r in RIGS]


def onsets(P, seg_plan):
    return P.song.notes[seg_plan.note_start:seg_plan.note_start + len(seg_plan.keyframes)]


@pytest.mark.parametrize("piece,rig", CASES)
def test_wrist_height_at_each_onset_rises_with_pitch(piece, rig):
    P = planned(piece, rig)
    pairs = 0
    for sp in P.plan.plans:
        notes = onsets(P, sp)
        heights = P.joint([n.onset_s for n in notes], "r_wrist")[:, 1]
        for i, a in enumerate(notes):
            for j, b in enumerate(notes):
                if a.pitch is None or b.pitch is None or a.pitch <= b.pitch:
                    continue
                pairs += 1
                assert heights[i] > heights[j], (sp.index, a, b)
    assert pairs > 100


@pytest.mark.parametrize("piece,rig", CASES)
def test_wrist_stops_suddenly_at_beat_onsets(piece, rig):
    """Speed in the first 240 fps frame after a beat (on the beat's grid and
    half a frame off it) is a small fraction of the arrival speed before."""
    P = planned(piece, rig)
    dt = 1.0 / HIGH_FPS
    checked = 0
    for sp in P.plan.plans:
        kf = sp.keyframes
        for k in np.nonzero(kf.kinds == Kind.BEAT)[0]:
            tb = kf.times[k]
            t_prev = kf.times[k - 1] if k > 0 else sp.right.start
            n_before = max(2, int(0.3 * (tb - t_prev) * HIGH_FPS))
            before = speeds(P.joint(tb + np.arange(-n_before, 1) * dt, "r_wrist"), dt).max()
            if before < 0.05:
                continue                    # the hand was already nearly still
            for shift in (0.0, 0.5 * dt):
                after = speeds(P.joint([tb + shift, tb + shift + dt], "r_wrist"), dt)[0]
                assert after <= 0.15 * before, (sp.index, k, before, after)
            checked += 1
    assert checked >= 20


@pytest.mark.parametrize("piece,rig", CASES)
def test_sweep_direction_alternates_between_segments(piece, rig):
    P = planned(piece, rig)
    frame = body_frame(P.rig, P.params)
    dirs = [sp.direction for sp in P.plan.plans]
    assert all(a == -b for a, b in zip(dirs, dirs[1:], strict=False))
    travel = np.array([np.diff(P.joint([sp.start_s, sp.end_s], "r_wrist")[:, 0])[0] * sp.direction
                       for sp in P.plan.plans])
    # Every sweep goes its way; one played smaller for the speed limits keeps
    # 30% of its width, unless a burst is too fast even so: the speed limit
    # wins and it narrows more (in the drum part as a melody, fills of 42 ms
    # hits after a turn: up to 30% of its sweeps).
    assert travel.min() > 0.0
    wide = 0.7 if piece == "drums" else 0.95
    assert np.mean(travel > 0.25 * frame.x_scale) >= wide, travel / frame.x_scale


@pytest.mark.parametrize("piece,rig", CASES)
def test_wrists_never_leave_reach(piece, rig):
    P = planned(piece, rig)
    times = np.arange(0.0, P.song.duration_s + 1.0, 1.0 / 60.0)
    dense = np.arange(0.0, min(P.song.duration_s, 30.0), 1.0 / HIGH_FPS)
    pos = P.fk(np.concatenate([times, dense]))[0]
    for side in ("r", "l"):
        reach = np.linalg.norm(pos[:, P.rig.index(f"{side}_wrist")]
                               - pos[:, P.rig.index(f"{side}_shoulder")], axis=1)
        limit = P.rig.arm_length("right" if side == "r" else "left") * P.params.reach_factor
        assert reach.max() <= limit + 1e-9, (side, reach.max(), limit)


@pytest.mark.parametrize("piece,rig", [(p, r) for p in ("demo", "folk", "drums") for r in RIGS])
def test_left_hand_extends_during_long_notes(piece, rig):
    P = planned(piece, rig, overrides=LEFT_OWN)
    frame = body_frame(P.rig, P.params)
    long_notes = [n for n in P.song.notes if not n.is_rest and longer(n.duration, P.params.long_note)]
    assert long_notes
    mids = [n.onset_s + 0.5 * n.duration_s for n in long_notes]
    left = P.joint(mids, "l_wrist")
    out = left - frame.home_left
    assert np.all(out[:, 0] > 0.15 * P.params.left_extend * frame.arm_left)  # outward (+x)
    assert np.all(np.linalg.norm(out, axis=1) > 0.3 * P.params.left_extend * frame.arm_left)
    # and between gestures it rests at home: just before each long note starts
    quiet = [n.onset_s - 1e-3 for n in long_notes
             if not any(m.onset_s < n.onset_s - 1e-3 < m.end_s + 0.5 for m in P.song.notes
                        if m is not n and (longer(m.duration, P.params.long_note) or m.duration < 2))]
    if quiet:
        assert np.abs(P.joint(quiet, "l_wrist") - frame.home_left).max() < 1e-6


def test_left_hand_drops_on_staccato_notes_and_stops_suddenly():
    from live.motion.gestures import inter_onset, staccato_timing
    P = planned("drums", overrides=LEFT_OWN)
    frame = body_frame(P.rig, P.params)
    drops = [staccato_timing(n, ioi, P.params) for seg in P.segments
             for n, ioi in zip(seg.notes, inter_onset(seg.notes), strict=True)]
    drops = [d for d in drops if d is not None]
    assert len(drops) >= 3
    bottom = P.joint([d[0] for d in drops], "l_wrist")
    assert np.all(bottom[:, 1] < frame.home_left[1] - 0.9 * P.params.staccato_drop * frame.arm_left)
    dt = 1.0 / HIGH_FPS
    for down_end, _, back_end in drops:
        v = speeds(P.joint(down_end + np.arange(-3, 2) * dt, "l_wrist"), dt)
        assert v[-1] < 0.1 * v[:-2].max()        # a rapid drop, then a sudden stop
        assert np.abs(P.joint([back_end], "l_wrist")[0] - frame.home_left).max() < 1e-9


def _angle_about(q: np.ndarray, axis: int) -> np.ndarray:
    return 2.0 * np.arctan2(q[:, axis], q[:, 3])


def _reversals(times: np.ndarray, angle: np.ndarray) -> np.ndarray:
    d = np.diff(angle)
    sign = np.sign(np.where(np.abs(d) < 1e-9, 0.0, d))
    moving = np.nonzero(sign)[0]
    s = sign[moving]
    return times[moving[1:][s[1:] != s[:-1]]]


@pytest.mark.parametrize("piece,rig", CASES)
def test_head_nods_land_on_beats_and_never_reverse_too_fast(piece, rig):
    P = planned(piece, rig)
    times = np.arange(0.0, P.song.duration_s, 1.0 / HIGH_FPS)
    pose = P.pose(times)
    nod = _angle_about(pose.rotations[:, P.rig.index("skullbase")], 0)
    sway = _angle_about(pose.rotations[:, P.rig.index("vl5")], 2)
    beats = np.array([n.onset_s for n in P.song.notes if n.is_beat])
    d = np.diff(nod)
    downs = times[1:-1][(d[:-1] > 0) & (d[1:] <= 0) & (nod[1:-1] > 1e-3)]
    assert len(downs) >= 10
    miss = np.array([np.abs(beats - t).min() for t in downs])
    assert miss.max() <= 1.0 / HIGH_FPS
    gap = P.params.min_reversal_s - 2.0 / HIGH_FPS
    for angle in (nod, sway):
        rev = _reversals(times, angle)
        assert len(rev) >= 10
        assert np.diff(rev).min() >= gap


@pytest.mark.parametrize("piece", list(PIECES))
def test_c1_at_regular_keyframes_and_broken_slope_at_beats(piece):
    P = planned(piece)
    regular, beats = [], []
    for sp in P.plan.plans:
        m = len(sp.keyframes)
        assert len(sp.chain) == m + 1          # lead-in, then one piece per note to the end
        angles = turn_angle(sp.chain)          # at K_0 .. K_(m-1)
        for k in range(1, m):                  # K_0 is the sweep's turn
            kind = sp.keyframes.kinds[k]
            (regular if kind == Kind.REGULAR else beats if kind == Kind.BEAT else []).append(
                angles[k])
    assert max(regular) < 1e-6
    beats = np.array(beats)
    assert np.median(beats) > 0.5 and np.mean(beats > 0.1) > 0.9
    # the same seen on the solved pose: velocity direction just before and after
    h = 1e-5
    for sp in P.plan.plans[:8]:
        for k in np.nonzero(sp.keyframes.kinds == Kind.REGULAR)[0]:
            if k == 0:
                continue
            t = sp.keyframes.times[k]
            a, b, c = P.joint([t - h, t, t + h], "r_wrist")
            cos = np.dot(b - a, c - b) / (np.linalg.norm(b - a) * np.linalg.norm(c - b))
            assert cos > math.cos(math.radians(2.0))


def path_excess(P) -> np.ndarray:
    """Per segment: trajectory length minus the keyframe polyline's length."""
    out = []
    for sp in P.plan.plans:
        xy = P.plan.world_right(np.linspace(sp.start_s, sp.end_s, 2000))
        path = np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()
        kp = np.vstack([sp.keyframes.points, xy[-1]])
        out.append(path - np.linalg.norm(np.diff(kp, axis=0), axis=1).sum())
    return np.array(out)


def test_e1_curves_are_larger_than_e2():
    e1, e2 = path_excess(planned("demo", "adult", "e1")), path_excess(planned("demo", "adult", "e2"))
    assert e1.mean() > 1.5 * e2.mean()
    assert np.mean(e1 > e2) >= 0.75
    assert planned("demo", "adult", "e1").params.l1 > planned("demo", "adult", "e2").params.l1


def test_sample_equals_sample_many():
    P = planned("folk")
    times = np.concatenate([[-5.0], np.linspace(0, P.song.duration_s + 3.0, 997)])
    many = P.plan.sample_many(times)
    for i, t in enumerate(times):
        one = P.plan.sample(float(t))
        for name in ("right_wrist", "left_wrist", "torso", "head"):
            assert np.abs(getattr(one, name) - getattr(many, name)[i]).max() < 1e-12


def test_live_appending_frame_by_frame_equals_offline():
    """The daemon appends each segment when the previous one's last keyframe is
    reached (or earlier) and samples frame by frame: same motion as offline."""
    P = planned("reel")
    offline = P.plan
    live = MotionPlan.empty(P.rig, P.params)
    state = MotionState()
    pending = list(P.segments)
    times = np.arange(0.0, P.song.duration_s + 1.0, 1.0 / 60.0)
    got = []
    for t in times:
        while pending and (state.time_s <= t or not live.plans):
            seg_plan, state = plan_segment(pending.pop(0), state, P.params, P.rig)
            live = live.appended(seg_plan)
        got.append(live.sample(float(t)).right_wrist)
    want = offline.sample_many(times).right_wrist
    assert np.abs(np.array(got) - want).max() < 1e-12


def test_late_segment_resumes_without_a_jump():
    P = planned("folk")
    segs = P.segments
    plan = MotionPlan.empty(P.rig, P.params)
    first, state = plan_segment(segs[0], MotionState(), P.params, P.rig)
    plan = plan.appended(first)
    now = segs[0].end_s + 0.2                         # the next segment comes late
    state = plan.resume_state(state, now)
    before = plan.sample(now).right_wrist
    late = replace_start(segs[1], now + 0.5)
    nxt, _ = plan_segment(late, state, P.params, P.rig)
    plan = plan.appended(nxt)
    after = plan.sample(now).right_wrist
    assert np.abs(after - before).max() < 1e-9
    ts = np.arange(now - 0.5, now + 1.0, 1e-3)
    assert speeds(plan.sample_many(ts).right_wrist, 1e-3).max() < 5.0


def replace_start(seg, start_s):
    from dataclasses import replace
    shift = start_s - seg.start_s
    return replace(seg, notes=tuple(replace(n, onset_s=n.onset_s + shift) for n in seg.notes))


@pytest.mark.parametrize("piece", list(PIECES))
def test_no_jumps_anywhere(piece):
    """Positions are continuous: at every part boundary (where a segment takes
    over) and across the whole piece at a fine step."""
    P = planned(piece)
    for t in P.plan.right.starts[1:] + tuple(sp.end_s for sp in P.plan.plans):
        a, b = P.plan.sample_many(np.array([t - 1e-6, t + 1e-6])).right_wrist
        assert np.linalg.norm(b - a) < 1e-4
    ts = np.arange(-1.0, P.song.duration_s + 2.0, 1e-3)
    step = np.linalg.norm(np.diff(P.plan.sample_many(ts).right_wrist, axis=0), axis=1)
    assert step.max() < 0.02                       # under 20 m/s: motion, not a jump


def test_ready_pose_before_first_segment_and_after_the_end():
    P = planned("drums")                          # its melody starts after ~2 s of silence
    frame = body_frame(P.rig, P.params)
    first = P.segments[0].start_s
    assert first > P.params.ease_s
    times = np.array([0.0, first - P.params.ease_s - 0.01])
    still = plan_song(P.segments, P.rig, P.params.with_overrides(idle=0.0))   # no idle
    for plan, tol in ((still, 1e-9), (P.plan, 0.01)):   # the idle: millimetres around it
        early = plan.sample_many(times)
        assert np.abs(early.right_wrist - frame.neutral_right).max() < tol
        assert np.abs(early.left_wrist - frame.home_left).max() < tol
        assert np.abs(early.head).max() < tol * 2 and np.abs(early.torso).max() < tol * 3
        late = plan.sample_many(np.array([P.segments[-1].end_s + P.params.ease_s + 0.5]))
        assert np.abs(late.right_wrist - frame.neutral_right).max() < tol
        assert np.abs(late.torso).max() < tol * 3
    # at the show's start the idle has not begun: exactly the ready pose
    assert np.abs(P.plan.sample(0.0).right_wrist - frame.neutral_right).max() < 1e-9


def test_a_long_silence_between_segments_returns_to_ready():
    s, segs = song("folk")
    rig = load_rig("adult")
    params = MotionParams()
    a, b = segs[3], replace_start(segs[4], segs[3].end_s + 8.0)
    frame = body_frame(rig, params)
    mid = a.end_s + 4.0
    got = plan_song([a, b], rig, params.with_overrides(idle=0.0)).sample(mid)
    assert np.abs(got.right_wrist - frame.neutral_right).max() < 1e-9
    assert abs(got.torso[2]) < 1e-12 and abs(got.head[0]) < 1e-12
    # and idles there: millimetres around the ready pose (docs/MOTION.md "Never frozen")
    got = plan_song([a, b], rig, params).sample(mid)
    assert 1e-4 < np.abs(got.right_wrist - frame.neutral_right).max() < 0.01


def test_param_changes_take_effect_from_the_next_segment():
    s, segs = song("demo")
    rig = load_rig("adult")
    e1 = MotionParams(l1=0.45, v_max=8.0, preset="e1")
    e2 = MotionParams(l1=0.08, preset="e2")
    mixed = plan_song(segs, rig, lambda k, _seg: e1 if k < 3 else e2)
    only1 = plan_song(segs, rig, e1)
    only2 = plan_song(segs, rig, e2)
    for k in range(3):
        assert np.array_equal(mixed.plans[k].right.ctrl, only1.plans[k].right.ctrl)
    assert mixed.plans[3].params is e2
    assert not np.allclose(mixed.plans[5].right.ctrl, only1.plans[5].right.ctrl)
    # from the first keyframe of segment 4 on, the shape follows e2's rules
    assert np.allclose(mixed.plans[5].right.ctrl[1:], only2.plans[5].right.ctrl[1:], atol=0.05)


def test_dropping_old_plans_keeps_the_present_unchanged():
    P = planned("folk")
    t = P.song.duration_s / 2
    trimmed = P.plan.since(t)
    assert 0 < len(trimmed.plans) < len(P.plan.plans)
    ts = np.linspace(t, P.song.duration_s + 2.0, 500)
    a, b = P.plan.sample_many(ts), trimmed.sample_many(ts)
    for name in ("right_wrist", "left_wrist", "torso", "head"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
