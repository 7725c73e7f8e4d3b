"""The production DP against the paper's reference DP and brute force."""
from __future__ import annotations

import math
from itertools import pairwise

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live.midi.notes import Note
from live.segmentation.dp import segment_notes, total_cost
from live.segmentation.objective import (
    SegmentParams,
    beat_density,
    feasible,
    segment_cost,
    segment_terms,
)
from live.segmentation.reference import brute_force, interval_dp
from tests.support.strategies import note_lists, segment_params


def n(pitch, duration=4.0, beat=False, rest=False, onset=0.0):
    return Note(onset, None if rest else pitch, duration, 0 if rest else 80, beat, rest)


@settings(max_examples=400, deadline=None)
@given(note_lists(max_size=10), segment_params())
def test_production_equals_reference_equals_brute_force(notes, params):
    production = total_cost(segment_notes(notes, params))
    _, reference = interval_dp(notes, params)
    exhaustive = brute_force(notes, params)
    assert math.isclose(production, reference, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(production, exhaustive, rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=200, deadline=None)
@given(note_lists(max_size=40), segment_params())
def test_segments_cover_all_notes_in_order_and_are_feasible(notes, params):
    segments = segment_notes(notes, params)
    assert segments[0].start == 0 and segments[-1].end == len(notes)
    for a, b in pairwise(segments):
        assert a.end == b.start
    for s in segments:
        assert feasible(s.end - s.start, s.duration, params)
        assert all(0.0 <= t <= 1.0 for t in s.terms)
        assert s.notes == tuple(notes[s.start:s.end])


@settings(max_examples=200, deadline=None)
@given(note_lists(max_size=40), segment_params())
def test_reference_boundaries_cost_what_it_says(notes, params):
    bounds, cost = interval_dp(notes, params)
    fixed = params.for_notes(notes)
    again = sum(segment_cost(notes[a:b], fixed) for a, b in pairwise(bounds))
    assert math.isclose(again, cost, rel_tol=1e-9, abs_tol=1e-9)


def test_terms_follow_design_section_2():
    params = SegmentParams(rho_ref=0.25)
    notes = [n(60, 4, beat=True), n(72, 4), n(67, 4), n(64, 4, beat=True)]
    f1, f2, f3, f4 = segment_terms(notes, params)
    assert f1 == 0.0                       # ends on a beat
    assert f2 == 0.0                       # range 12 == ideal
    assert math.isclose(f3, abs(2 / 16 - 0.25) / 0.25)
    assert f4 == 0.0                       # 16 sixteenths == ideal
    f1, f2, f3, f4 = segment_terms(notes[:3], params)
    assert f1 == 1.0                       # ends on a regular note
    assert f4 == pytest.approx(4 / 16)
    assert segment_terms([n(60, 2), n(0, 2, rest=True)], params)[0] == 0.0  # a rest ends well
    assert segment_terms([n(60, 2)], params)[1] == 1.0  # one pitch: range 0, far from 12


def test_time_weight_floors_at_half_the_ideal_duration():
    params = SegmentParams(weights=(1, 0, 0, 0), rho_ref=0.0)
    short = [n(60, 1)]
    assert segment_cost(short, params) == pytest.approx(1.0 * 0.5)
    long = [n(60, 32)]
    assert segment_cost(long, params) == pytest.approx(2.0)


def test_density_term_is_zero_without_reference_and_one_without_duration():
    assert segment_terms([n(60, 4, beat=True)], SegmentParams(rho_ref=0.0))[2] == 0.0
    assert segment_terms([n(60, 0, beat=True)], SegmentParams(rho_ref=0.5))[2] == 1.0


def test_one_note_segments_are_always_feasible():
    params = SegmentParams(min_notes=3, max_notes=4, max_duration=8)
    assert feasible(1, 64.0, params)
    assert not feasible(2, 4.0, params)
    assert not feasible(3, 9.0, params)
    notes = [n(60, 64), n(62, 64)]
    assert [(s.start, s.end) for s in segment_notes(notes, params)] == [(0, 1), (1, 2)]


def test_rho_ref_comes_from_the_piece_unless_fixed():
    notes = [n(60, 4, beat=True), n(62, 4), n(64, 8, beat=True)]
    assert SegmentParams().for_notes(notes).rho_ref == pytest.approx(2 / 16)
    assert SegmentParams(rho_ref=0.3).for_notes(notes).rho_ref == 0.3
    assert beat_density([]) == 0.0


def test_prefers_ending_segments_on_beats():
    # Eight bars of quarter notes, a beat on every bar's downbeat: the optimum
    # should cut right after beat notes (f1 = 0), not after ordinary notes.
    notes = []
    for bar in range(8):
        for q in range(4):
            notes.append(n(60 + (q * 3 + bar) % 13, 4, beat=(q == 3)))
    segments = segment_notes(notes, SegmentParams())
    assert all(s.notes[-1].is_beat for s in segments)


def test_empty_input_has_no_segments():
    assert segment_notes([], SegmentParams()) == ()
    assert interval_dp([], SegmentParams()) == ([0], 0.0)


@settings(max_examples=50, deadline=None)
@given(note_lists(min_size=2, max_size=30), st.integers(1, 6))
def test_more_room_never_costs_more(notes, max_notes):
    # Raising max_notes only adds candidate segments: the optimum cannot get worse.
    tight = SegmentParams(max_notes=max_notes, min_notes=1).for_notes(notes)
    loose = SegmentParams(max_notes=max_notes + 2, min_notes=1, rho_ref=tight.rho_ref)
    assert total_cost(segment_notes(notes, loose)) <= total_cost(segment_notes(notes, tight)) + 1e-9
