"""The online segmenter against the offline optimum."""
from __future__ import annotations

import math
from itertools import pairwise

from hypothesis import given, settings
from hypothesis import strategies as st

from live.segmentation.dp import segment_notes, total_cost
from live.segmentation.objective import SegmentParams
from live.segmentation.online import OnlineSegmenter, arrival_s, simulate_online
from tests.support.strategies import note_lists, segment_params


def covers(segments, n):
    assert segments[0].start == 0 and segments[-1].end == n
    for a, b in pairwise(segments):
        assert a.end == b.start


@settings(max_examples=300, deadline=None)
@given(note_lists(max_size=60), segment_params())
def test_exact_commits_only_equal_offline(notes, params):
    params = params.for_notes(notes)
    segmenter = OnlineSegmenter(params)
    online = []
    for note in notes:
        online += segmenter.push(note)
    online += segmenter.flush()
    covers(online, len(notes))
    assert math.isclose(total_cost(online), total_cost(segment_notes(notes, params)),
                        rel_tol=1e-9, abs_tol=1e-9)
    assert segmenter.stats.forced_commits == 0


@settings(max_examples=200, deadline=None)
@given(note_lists(max_size=60), segment_params())
def test_lookahead_longer_than_the_piece_equals_offline(notes, params):
    params = params.for_notes(notes)
    longer = notes[-1].end_s + 10.0
    online, stats = simulate_online(notes, params, lookahead_s=longer)
    covers(online, len(notes))
    assert stats.forced_commits == 0
    assert math.isclose(total_cost(online), total_cost(segment_notes(notes, params)),
                        rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=300, deadline=None)
@given(note_lists(max_size=60), segment_params(), st.sampled_from([0.0, 0.1, 0.3, 1.0]))
def test_short_lookahead_never_beats_offline(notes, params, lookahead):
    params = params.for_notes(notes)
    online, _ = simulate_online(notes, params, lookahead_s=lookahead)
    covers(online, len(notes))
    offline = total_cost(segment_notes(notes, params))
    assert total_cost(online) >= offline - 1e-9


def test_forced_commits_fire_with_no_lookahead_and_report_the_gap():
    from live.midi.notes import Note as N
    notes = [N(i * 0.5, 60 + (i * 5) % 12, 4.0, 80, i % 3 == 0, False) for i in range(60)]
    params = SegmentParams().for_notes(notes)
    online, stats = simulate_online(notes, params, lookahead_s=0.0)
    assert stats.forced_commits > 0
    offline = total_cost(segment_notes(notes, params))
    gap = total_cost(online) - offline
    assert gap >= -1e-9
    print(f"zero look-ahead: {stats.forced_commits} forced commits, gap {gap:.4f} over {offline:.4f}")


def test_window_stays_bounded_on_a_long_stream():
    from live.midi.notes import Note as N
    notes = [N(i * 0.25, 55 + (i * 7) % 19, 2.0, 70, i % 4 == 0, False) for i in range(5000)]
    params = SegmentParams(max_notes=24).for_notes(notes)
    segmenter = OnlineSegmenter(params)
    for note in notes:
        segmenter.push(note)
    assert segmenter.stats.window_max < 10 * params.max_notes
    assert segmenter.stats.exact_commits > 10
    assert segmenter.committed > len(notes) - 10 * params.max_notes


def test_arrival_waits_for_the_note_end_and_the_beat_window():
    from live.midi.notes import Note as N
    assert arrival_s(N(1.0, 60, 4.0, 80, False, False, 0.125), 0.04) == 1.5
    assert arrival_s(N(1.0, 60, 0.0, 80, False, False, 0.125), 0.04) == 1.04


def test_parameter_change_applies_to_pending_notes_only():
    from live.midi.notes import Note as N
    notes = [N(i * 0.5, 60 + i % 12, 4.0, 80, i % 4 == 3, False) for i in range(40)]
    params = SegmentParams().for_notes(notes)
    segmenter = OnlineSegmenter(params)
    committed = []
    for note in notes[:30]:
        committed += segmenter.push(note)
    before = list(committed)
    segmenter.set_params(SegmentParams(max_notes=4, rho_ref=params.rho_ref))
    for note in notes[30:]:
        committed += segmenter.push(note)
    committed += segmenter.flush()
    assert committed[: len(before)] == before
    assert all(s.end - s.start <= 4 for s in committed[len(before):] if s.start >= 30)
    covers(committed, len(notes))
