"""The note model on live-style message streams (docs/DESIGN.md §1)."""
from __future__ import annotations

import random
from itertools import pairwise

import mido
import pytest

from live.midi.notes import Note, NoteTracker, sixteenth_seconds


def on(note, velocity=80, channel=0):
    return mido.Message("note_on", note=note, velocity=velocity, channel=channel)


def off(note, channel=0, zero_velocity=False):
    if zero_velocity:
        return mido.Message("note_on", note=note, velocity=0, channel=channel)
    return mido.Message("note_off", note=note, channel=channel)


def run(tracker, events, end_s=None):
    out = []
    for t, msg in events:
        tracker.feed(t, msg)
        out += tracker.advance(t)
    out += tracker.flush(end_s if end_s is not None else (events[-1][0] if events else 0.0))
    return out


def tracker(**kw):
    kw.setdefault("melody", 0)
    kw.setdefault("rhythm", 9)
    kw.setdefault("tempo_bpm", 120.0)
    return NoteTracker(**kw)


def test_velocity_zero_is_a_note_off_and_duration_is_in_sixteenths():
    notes = run(tracker(), [(0.0, on(60)), (0.5, off(60, zero_velocity=True)),
                            (0.5, on(62, 127)), (0.75, off(62))])
    assert [(n.pitch, n.duration, n.intensity) for n in notes] == [(60, 4.0, 80), (62, 2.0, 120)]
    assert sixteenth_seconds(120) == 0.125


def test_skyline_keeps_the_top_of_a_chord_and_ignores_its_other_offs():
    events = [(0.0, on(60)), (0.005, on(67)), (0.012, on(64)),   # one chord: top is 67
              (0.3, off(60)), (0.4, off(64)),                    # not the melody's offs
              (0.5, off(67)), (0.6, on(72)), (0.8, off(72))]
    notes = run(tracker(), events)
    assert [n.pitch for n in notes] == [67, 72]
    assert notes[0].duration == pytest.approx(4.0)


def test_a_new_onset_ends_the_sounding_melody_note():
    notes = run(tracker(), [(0.0, on(60)), (0.25, on(62)), (0.5, off(60)), (0.6, off(62))])
    assert [(n.pitch, n.duration) for n in notes] == [(60, 2.0), (62, pytest.approx(2.8))]


def test_rests_fill_silences_of_a_sixteenth_or_more():
    events = [(0.0, on(60)), (0.5, off(60)),
              (0.6, on(62)), (1.0, off(62)),       # 0.1 s gap < one sixteenth: no rest
              (1.25, on(64)), (1.5, off(64))]      # 0.25 s gap: a 2-sixteenth rest
    notes = run(tracker(), events)
    assert [n.is_rest for n in notes] == [False, False, True, False]
    rest = notes[2]
    assert rest.pitch is None and rest.intensity == 0 and rest.duration == pytest.approx(2.0)
    assert rest.onset_s == pytest.approx(1.0)


def test_long_silence_gives_one_rest_clipped_to_64_sixteenths():
    notes = run(tracker(), [(0.0, on(60)), (0.5, off(60)), (20.0, on(62)), (20.5, off(62))])
    assert [n.is_rest for n in notes] == [False, True, False]
    assert notes[1].duration == 64.0


def test_beats_come_from_rhythm_onsets_within_the_window():
    events = [(0.0, on(36, channel=9)), (0.03, on(60)), (0.4, off(60)),
              (0.5, on(62)), (0.6, on(38, channel=9)), (0.9, off(62)),   # 100 ms late: no
              (1.0, on(64)), (1.035, on(42, channel=9)), (1.2, off(64))]  # 35 ms: yes
    notes = run(tracker(), events)
    assert [n.is_beat for n in notes if not n.is_rest] == [True, False, True]


def test_note_is_not_final_until_it_ends_and_its_beat_window_passes():
    t = tracker()
    t.feed(0.0, on(60))
    assert t.advance(5.0) == []            # still sounding
    t.feed(5.0, off(60))
    assert t.advance(5.0) != []            # ended long after its onset window
    t.feed(6.0, on(62))
    t.feed(6.01, off(62))
    early = t.advance(6.02)                # the rest before it is final, the note not yet
    assert [n.is_rest for n in early] == [True]
    later = t.advance(6.05)
    assert [n.pitch for n in later] == [62]


def test_stuck_note_is_closed_after_max_note_s():
    t = tracker(max_note_s=2.0)
    t.feed(0.0, on(60))
    notes = t.advance(2.5)
    assert len(notes) == 1 and notes[0].duration == pytest.approx(16.0)
    assert t.stats.stuck_closed == 1
    t.feed(3.0, off(60))  # the late note_off changes nothing
    assert t.advance(3.1) == []


def test_midi_clock_sets_tempo_and_grid_beats():
    t = tracker(rhythm=None)
    period = 60.0 / 90.0 / 24        # 90 bpm
    clock = mido.Message("clock")
    t.feed(0.0, mido.Message("start"))
    events = [(k * period, clock) for k in range(24 * 4)]
    events += [(24 * period, on(60)), (30 * period, off(60)),
               (36 * period, on(62)), (42 * period, off(62))]
    events.sort(key=lambda e: e[0])
    notes = run(t, events)
    assert t.tempo_bpm == pytest.approx(90.0, rel=1e-6)
    assert [n.is_beat for n in notes if not n.is_rest] == [True, False]   # on a quarter / off it
    assert notes[0].duration == pytest.approx(1.0, rel=1e-6)            # 6 clocks = a sixteenth


def test_stop_pauses_clock_beats_and_songpos_moves_the_grid():
    t = tracker(rhythm=None)
    clock = mido.Message("clock")
    t.feed(0.0, mido.Message("start"))
    t.feed(0.0, clock)                               # beat 0
    t.feed(0.01, mido.Message("stop"))
    for k in range(30):
        t.feed(0.02 + k * 0.01, clock)               # ignored while stopped
    t.feed(0.5, mido.Message("songpos", pos=4))     # a quarter note boundary (4 sixteenths)
    t.feed(0.5, mido.Message("continue"))
    t.feed(0.6, clock)                               # clock 24: a beat
    assert list(t._rhythm_onsets) == [0.0, 0.6]


def test_fixed_tempo_ignores_file_and_clock():
    t = tracker(fixed_tempo=True, tempo_bpm=100.0)
    t.feed(0.0, mido.MetaMessage("set_tempo", tempo=500000))
    assert t.tempo_bpm == 100.0
    t2 = tracker()
    t2.feed(0.0, mido.MetaMessage("set_tempo", tempo=1_000_000))
    assert t2.tempo_bpm == 60.0


def _random_stream(rng, n):
    t = 0.0
    events = []
    for _ in range(n):
        t += rng.choice([0.0, 0.005, 0.03, 0.1, 0.25, 0.5])
        ch = rng.choice([0, 0, 0, 9, 3])
        kind = rng.random()
        if kind < 0.5:
            events.append((t, on(rng.randint(40, 90), rng.randint(0, 127), ch)))
        elif kind < 0.9:
            events.append((t, off(rng.randint(40, 90), ch)))
        else:
            events.append((t, mido.Message("clock")))
    return events


@pytest.mark.parametrize("seed", range(20))
def test_when_advance_is_called_does_not_change_the_notes(seed):
    # A file calls advance at every event; a live worker at its own pace.
    # Both must hand over the same notes.
    rng = random.Random(seed)
    events = _random_stream(rng, 400)
    every_event = run(tracker(), events, end_s=events[-1][0] + 1)
    lazy = tracker()
    out = []
    for t, msg in events:
        lazy.feed(t, msg)
        if rng.random() < 0.1:
            out += lazy.advance(t + rng.random() * 0.01)
    out += lazy.flush(events[-1][0] + 1)
    assert out == every_event
    assert all(a.onset_s <= b.onset_s for a, b in pairwise(out))
    assert all(0 <= n.duration <= 64 and 0 <= n.intensity <= 120 for n in out)


def test_note_json_has_the_contract_fields():
    doc = Note(1.0, None, 2.0, 0, False, True).as_json()
    assert doc == {"onset_s": 1.0, "pitch": None, "duration": 2.0, "intensity": 0,
                   "is_beat": False, "is_rest": True}
