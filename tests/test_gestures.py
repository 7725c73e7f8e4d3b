"""Left hand, head nods, torso sways (paper V.G, docs/DESIGN.md §4.5, §4.6)."""
from __future__ import annotations

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.midi.notes import Note
from live.motion.gestures import (
    FAR_PAST,
    RhythmState,
    inter_onset,
    is_staccato,
    left_hand,
    long_runs,
    nods,
    settle_tail,
    sways,
)
from live.motion.params import MotionParams
from live.motion.reach import body_frame

S16 = 0.125
P = MotionParams()


def note(t, pitch, dur, beat=False):
    return Note(t, pitch, dur, 0 if pitch is None else 100, beat, pitch is None, S16)


def test_inter_onset_skips_rests_and_is_unknown_for_the_last_note():
    notes = (note(0.0, 60, 1), note(0.5, None, 3), note(1.0, 62, 2), note(1.25, 64, 2))
    assert inter_onset(notes) == [1.0, 0.5, 0.25, None]
    trailing = (note(0.0, 60, 1), note(0.125, None, 4))
    assert inter_onset(trailing)[0] == pytest.approx(trailing[1].end_s)


def test_staccato_sounds_under_half_its_inter_onset_interval():
    assert is_staccato(note(0.0, 60, 1), 0.5, P)        # 0.125 s of 0.5 s
    assert not is_staccato(note(0.0, 60, 3), 0.5, P)    # 0.375 s of 0.5 s
    assert not is_staccato(note(0.0, 60, 1), None, P)
    assert not is_staccato(note(0.0, 60, 6), 5.0, P)    # a long note extends instead


def test_long_notes_merge_into_runs():
    notes = (note(0.0, 60, 4), note(0.5, 62, 6), note(1.25, 64, 8), note(2.25, 65, 2),
             note(2.5, 67, 5))
    runs = long_runs(notes, P)
    assert [(a, b) for a, b, _ in runs] == [(0.5, 2.25), (2.5, 2.5 + 5 * S16)]


def test_left_hand_goes_out_for_long_notes_and_always_comes_home():
    frame = body_frame(load_rig("child"), P)
    notes = (note(0.0, 60, 8), note(1.0, 62, 1), note(1.5, 64, 2))
    pieces = left_hand(notes, frame, P)
    mid = pieces.sample(np.array([0.5]))[0]
    assert mid[0] - frame.home_left[0] > 0.1 * frame.arm_left
    assert np.allclose(pieces.sample(np.array([-1.0, 1.0, 1.4999, 3.0])), frame.home_left)
    drop = pieces.sample(np.array([1.0 + 0.125]))[0]                # the staccato at 1.0
    assert drop[1] < frame.home_left[1] - 0.5 * P.staccato_drop * frame.arm_left


def test_nods_land_on_beats_and_keep_the_minimum_time_between_reversals():
    beats = [(t, 100) for t in np.arange(0.0, 6.0, 0.2)]            # 300 bpm: too fast to nod on each
    times, values, state = nods(beats, RhythmState(), P)
    times, values = np.array(times[1:]), np.array(values[1:])
    downs = times[values > 0]
    assert set(np.round(downs, 9)) <= set(np.round([b for b, _ in beats], 9))
    assert len(downs) >= 6
    extremes = times[np.r_[True, np.diff(values) != 0]]
    assert np.diff(extremes).min() >= P.min_reversal_s - 1e-9
    assert state.nod_up_s == pytest.approx(downs[-1] + max(P.min_reversal_s, P.nod_s))


def test_the_state_carries_the_minimum_interval_across_segments():
    _, _, state = nods([(1.0, 100)], RhythmState(), P)
    times, values, _ = nods([(state.nod_up_s + 0.1, 100)], state, P)
    assert max(values) == 0.0                                       # too soon: skipped
    _, _, s2 = sways([(1.0, 100)], RhythmState(), FAR_PAST, P)
    times, values, s3 = sways([(1.1, 100), (1.5, 100)], s2, FAR_PAST, P)
    assert times[-1] == 1.5 and s3.sway_sign == 1


def test_sways_alternate_and_return_upright_after_a_silence():
    beats = [(1.0, 120), (1.6, 120), (2.2, 120), (9.0, 120)]
    times, values, state = sways(beats, RhythmState(), FAR_PAST, P)
    at = dict(reversed(list(zip(times, values, strict=True))))           # the first value at each time
    assert [np.sign(at[b]) for b, _ in beats] == [1, -1, 1, -1]
    between = [v for t, v in zip(times, values, strict=True) if 2.2 < t < 9.0]
    assert 0.0 in between                                   # upright during the silence
    tail = settle_tail(times, values, 10.0, P.ease_s)
    assert tail.sample(np.array([10.0 + P.ease_s + 0.1]))[0] == 0.0


def test_notated_durations_decide_on_the_tick_grid():
    # 4.000000000000001 and 3.9999999999999982 are the same quarter note.
    for dur in (4.000000000000001, 3.9999999999999982, 4.0, 4 - 1 / 120):
        assert long_runs((note(0.0, 60, dur),), P) == []
        # an eighth-of-a-quarter ratio exactly met is not staccato
        assert not is_staccato(note(0.0, 60, dur / 2), dur * S16, P)
    assert long_runs((note(0.0, 60, 4.5),), P)
    assert is_staccato(note(0.0, 60, 1.9), 0.5, P)


@pytest.mark.parametrize("piece", ["demo", "folk"])
def test_equal_notated_values_get_equal_gestures_on_real_pieces(piece):
    from tests.support.motion_support import song
    s, _ = song(piece)
    pitched = [n for n in s.notes if not n.is_rest]
    grid = {round(n.duration * 96) / 96 for n in pitched}     # values, finer than the tolerance
    for limit in sorted(v for v in grid if 1.0 <= v <= 16.0):
        params = P.with_overrides(long_note=limit)
        for value in grid:
            same = [n for n in pitched if round(n.duration * 96) / 96 == value]
            decided = {bool(long_runs((n,), params)) for n in same}
            assert len(decided) == 1, (limit, value)
            if value <= limit:
                assert decided == {False}, (limit, value)
