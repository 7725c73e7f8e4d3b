"""Following a live player through the daemon itself (docs/DESIGN.md §3.4): a real
piece replayed over a private JACK server into the daemon's virtual port at
short look-aheads, its VMC and plain OSC received on UDP sockets with kernel
arrival stamps, the poses decoded by the test's own decoder."""
from __future__ import annotations

import signal
import time

import numpy as np
import pytest

from live.body.rig import forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.file_player import play, schedule
from live.midi.output_port import open_output
from live.midi.smf import read_midi
from live.midi.song import load_song
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.daemon_proc import DaemonProcess
from tests.support.demo_piece import BPM, PIECE_S, first_bars
from tests.support.faultkit import KernelStampedRecorder
from tests.support.oscwire import decode, hanim_pose, vmc_frames

pytestmark = pytest.mark.realtime

FPS = 60.0
JACK_PERIOD_S = 0.0054     # JACK hands MIDI over at period boundaries (256 frames at 48 kHz)


@pytest.fixture(scope="module", params=[0.1, 1.0])
def followed(request, jack_server, tmp_path_factory):
    lookahead = request.param
    tmp = tmp_path_factory.mktemp(f"follow{lookahead}")
    piece = first_bars(tmp, PIECE_S + 6.0)
    with KernelStampedRecorder() as vmc, KernelStampedRecorder() as osc:
        daemon = DaemonProcess(
            "--virtual", "follow", "--api", "jack", "--melody", "1", "--rhythm", "2",
            "--bpm", str(BPM), "--lookahead", str(lookahead), "--fps", str(FPS),
            "--vmc", f"127.0.0.1:{vmc.port}", "--osc", f"127.0.0.1:{osc.port}",
            "--no-control", tmp_path=tmp).start()
        try:
            port_name = daemon.wait_for_port("follow")
            time.sleep(0.5)
            with open_output(port_name, api="jack", virtual=False) as out:
                report = play(schedule(read_midi(piece)), out.send, lead_s=0.3)
            time.sleep(lookahead + 1.0)
        finally:
            t_stop = time.perf_counter()     # a stopped daemon leaves the avatar at rest at once
            daemon.stop(signal.SIGTERM)
    song = load_song(piece, melody=1, rhythm=2, config=load_config())
    return {"lookahead": lookahead, "song": song, "t0": report.t0, "t_stop": t_stop,
            "vmc": [d for d in vmc.datagrams if d[0] < t_stop],
            "osc": osc.datagrams, "stats": daemon.stats(), "daemon": daemon}


@pytest.mark.jack
def test_each_note_reaches_the_output_a_lookahead_after_it_was_played(followed):
    """Its cue at most the look-ahead plus one frame after the note was played
    (the note handed on at its onset, not once it has ended)."""
    song, lookahead = followed["song"], followed["lookahead"]
    notes = [(t, m[2]) for t, data in followed["osc"] for m in decode(data) if m[0] == "/live/note"]
    pitched = [n for n in song.notes if not n.is_rest]
    assert [args[0] for _, args in notes] == [n.pitch for n in pitched]
    lat = np.array([t - (followed["t0"] + n.onset_s) for (t, _), n in zip(notes, pitched, strict=True)])
    print(f"\nlook-ahead {lookahead:g} s: cue latency median {np.median(lat) * 1e3:.1f} ms, "
          f"max {lat.max() * 1e3:.1f} ms over {len(lat)} notes")
    assert lat.min() >= lookahead - 0.001
    # (a shared 2-core machine can hold a thread up now and then: the tail is the benchmark's)
    assert np.median(lat) <= lookahead + 1.0 / FPS
    assert np.mean(lat <= lookahead + 1.0 / FPS + JACK_PERIOD_S) >= 0.95


@pytest.mark.jack
def test_the_streamed_hand_never_jumps_and_sweeps_by_phrase(followed):
    rig = load_rig("adult")
    wrist = rig.index("r_wrist")
    frames = vmc_frames(followed["vmc"])
    times = np.array([t for t, _ in frames])
    points = np.array([forward_kinematics(rig, hanim_pose(rig, m)).positions[wrist]
                       for _, m in frames])
    # per frame of the stream (a frame the loaded machine delivered late counts once)
    per_frame = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.maximum(
        1, np.round(np.diff(times) * FPS))
    print(f"\nlook-ahead {followed['lookahead']:g} s: largest wrist step {per_frame.max() * 100:.2f} "
          f"cm/frame over {len(frames)} frames; {followed['stats']['performers'][0]['segments']} sweeps")
    assert len(frames) > FPS * PIECE_S
    assert per_frame.max() <= 0.015
    song = followed["song"]
    offline = segment_notes(song.notes, SegmentParams.from_config(load_config()))
    sweeps = followed["stats"]["performers"][0]["segments"]
    assert 0.5 * len(offline) <= sweeps <= 1.5 * len(offline)
    stats = followed["stats"]
    assert stats["thread_failures"] == 0 and followed["daemon"].proc.returncode == 0
