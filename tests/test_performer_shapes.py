"""The performer on real pieces made as a new user would make them with mido: a
crescendo widens the sweep and a diminuendo narrows it; segment widths vary
with the music on every piece; a long silence in every part lowers the arms
and the entry comes with a preparation a beat before it, live as offline; a
bass only between the beats still leaves the melody's notes on the metre's
beats their ictus."""
from __future__ import annotations

from pathlib import Path

import mido
import numpy as np
import pytest

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.edits import revoiced, silenced, timed_events, track_from
from live.midi.file_player import schedule
from live.midi.notes import METRE
from live.midi.smf import read_midi
from live.midi.song import DEMO_FILE, load_song
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.motion.reach import body_frame
from live.runtime.band import PerformerSetup, build_performers
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.demo_piece import BPM, first_bars

DATA = Path(__file__).resolve().parent / "data" / "midi" / "permissive"
DUSTY = DATA / "folk_english_dusty_miller_magenta.mid"
NANCY = DATA / "folk_english_william_and_nancy_magenta.mid"
CONFIG = load_config()


def _plan(path, config=CONFIG):
    song = load_song(str(path), config=config)
    segs = segment_notes(song.notes, SegmentParams.from_config(config).for_notes(song.notes))
    return song, plan_song(segs, load_rig("adult"), MotionParams.from_config(config))


def _widths(plan):
    return np.array([np.ptp(plan.world_right(np.linspace(sp.start_s, sp.end_s, 60))[:, 0])
                     for sp in plan.plans])


def off_beat_bass(src, dst, melody_channel=0):
    """The melody of ``src`` alone over a bass that plays only halfway between its beats."""
    mid = mido.MidiFile(src)
    tpb = mid.ticks_per_beat
    out = mido.MidiFile(type=1, ticks_per_beat=tpb)
    end = 0
    for tr in mid.tracks:
        kept = [(t, m) for t, m in timed_events(tr)
                if not hasattr(m, "channel") or m.channel == melody_channel]
        end = max([end] + [t for t, _ in kept])
        out.tracks.append(track_from(kept))
    bass = []
    for k in range(end // tpb):
        t = k * tpb + tpb // 2
        bass += [(t, mido.Message("note_on", channel=2, note=40, velocity=70)),
                 (t + tpb // 4, mido.Message("note_off", channel=2, note=40))]
    out.tracks.append(track_from(bass))
    out.save(dst)
    on_beat = sorted({t for t, m in timed_events(mid.tracks[1]) if m.type == "note_on"
                      and m.velocity and m.channel == melody_channel and t % tpb == 0})
    tempo = next(m.tempo for tr in mid.tracks for m in tr if m.type == "set_tempo")
    return [mido.tick2second(t, tpb, tempo) for t in on_beat]


@pytest.mark.parametrize("src", [DEMO_FILE, DUSTY, NANCY], ids=["air", "dusty", "nancy"])
def test_a_crescendo_widens_the_sweep_and_a_diminuendo_narrows_it(src, tmp_path):
    ratios = []
    for lo, hi in ((30, 120), (120, 30)):
        song, plan = _plan(revoiced(src, tmp_path / f"{lo}.mid", lo, hi))
        w = _widths(plan)
        mid = np.array([0.5 * (sp.start_s + sp.end_s) for sp in plan.plans])
        third = song.duration_s / 3.0
        ratios.append(w[mid > 2 * third].mean() / w[mid < third].mean())
    assert ratios[0] >= 1.2, ratios
    assert ratios[1] <= 1.0 / 1.2, ratios


# drum grooves of a few bars: 2 and 4 sweeps, too few to measure a spread of
SHORT_GROOVES = {"drumkit_on_channel1_funk_kit_tonejs.mid", "drums_blues_shuffle_112bpm_gmd.mid"}
PIECES = ["demo"] + sorted(p.name for p in DATA.glob("*.mid") if p.name not in SHORT_GROOVES)


@pytest.mark.parametrize("piece", PIECES)
def test_segment_widths_vary_with_the_music(piece):
    song, plan = _plan(DEMO_FILE if piece == "demo" else DATA / piece)
    w = _widths(plan)
    assert len(w) >= 6, f"{len(w)} segments: too few to measure a spread"
    assert w.std() / w.mean() >= 0.10, w.std() / w.mean()


@pytest.mark.parametrize("piece", sorted(SHORT_GROOVES))
def test_the_short_grooves_are_too_short_to_measure(piece):
    assert len(_widths(_plan(DATA / piece)[1])) < 6


def _silence_checks(plan, cut, gap, rig):
    frame = body_frame(rig, MotionParams.from_config(CONFIG))
    entry = cut + gap
    t = np.arange(cut, entry, 1.0 / 60.0)
    right = plan.world_right(t)
    # settled low (near the low rest, below the ready pose) within ~2 s and held there
    settled = t >= cut + 2.0
    wait = settled & (t < entry - 1.6)
    far = np.linalg.norm(right[wait] - frame.low_right, axis=1)
    assert far.max() < 0.03, far.max()
    assert right[wait, 1].max() < frame.neutral_right[1] - 0.1
    # the settle is eased: no jump from one frame to the next
    assert np.linalg.norm(np.diff(right[t < cut + 2.0], axis=0), axis=1).max() * 60 < 1.5
    # breathing on while it waits: both hands move a little
    left = plan.sample_many(t[wait]).left_wrist
    assert np.ptp(right[wait, 1]) > 0.002 and np.ptp(left[:, 1]) > 0.002
    # the return is a preparation: still low until about a beat before the entry
    beat = 60.0 / BPM
    rising = t[np.linalg.norm(right - frame.low_right, axis=1) > 0.05]
    rising = rising[rising > cut + 2.0]
    assert len(rising) and entry - 1.6 * beat <= rising[0] <= entry - 0.4 * beat, \
        (rising[:1], entry, beat)


def test_a_long_silence_lowers_the_arms_and_the_entry_is_prepared(tmp_path):
    cut = silenced(DEMO_FILE, tmp_path / "gap.mid", 30.0, 12.0)
    _song, plan = _plan(tmp_path / "gap.mid")
    _silence_checks(plan, cut, 12.0, load_rig("adult"))


def test_the_live_performer_lowers_and_prepares_as_offline(tmp_path):
    path = tmp_path / "gap.mid"
    cut = silenced(first_bars(tmp_path, 16.0), path, 6.0, 8.0)
    config = load_config()
    song = load_song(path, melody=1, rhythm=2, config=config)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    config["segment"]["rho_ref"] = params.rho_ref
    offline = plan_song(segment_notes(song.notes, params), load_rig("adult"),
                        MotionParams.from_config(config))
    end = song.notes[-1].end_s
    perf = build_performers(config, PerformerSetup(melody=1, rhythm=2), None, end + 2.0, BPM)[0]
    start = 100.0                                   # the daemon's clock is not the file's
    for t, message in schedule(read_midi(path)):
        perf.feed(start + t, message)
        perf.advance(start + t)
    perf.finish(start + end + 1.0)
    _silence_checks(offline, cut, 8.0, load_rig("adult"))
    times = np.arange(cut, cut + 8.0 + 0.5, 1.0 / 60.0)
    d = np.linalg.norm(offline.world_right(times) - perf.plan.world_right(times + start), axis=1)
    assert d.max() < 0.01, d.max()


def test_an_off_beat_bass_leaves_the_beats_to_the_metre(tmp_path):
    on_beat = off_beat_bass(DEMO_FILE, tmp_path / "offbeat.mid")
    song = load_song(str(tmp_path / "offbeat.mid"), config=CONFIG)
    assert song.rhythm_source == "channel"
    notes = {round(n.onset_s, 3): n for n in song.notes if not n.is_rest}
    grid = [notes[round(t, 3)] for t in on_beat if round(t, 3) in notes]
    assert len(grid) >= 30
    share = np.mean([n.is_beat for n in grid])
    assert share >= 0.7, share
    assert {n.beat_from for n in grid if n.is_beat} == {METRE}
    # the bass's own hits between the beats are not the ictus
    between = [n for t, n in notes.items() if all(abs(t - b) > 0.05 for b in on_beat)]
    assert np.mean([n.is_beat for n in between]) < 0.1
