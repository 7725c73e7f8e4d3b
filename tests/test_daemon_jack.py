"""The live daemon end to end (docs/DESIGN.md §7): a real MIDI file replayed into the
daemon's virtual JACK port, its VMC and plain OSC received on UDP sockets and
decoded by the test's own decoder, compared with the offline render."""
from __future__ import annotations

import math
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from live.body.rig import forward_kinematics
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.midi.file_player import play, schedule
from live.midi.output_port import open_output
from live.midi.smf import read_midi
from live.midi.song import load_song
from live.motion.params import MotionParams
from live.render.offline import render_song
from live.segmentation.dp import segment_notes
from live.segmentation.objective import SegmentParams
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.demo_piece import BPM, PIECE_S, first_bars
from tests.support.faultkit import KernelStampedRecorder
from tests.support.jack import wait_until
from tests.support.oscwire import UdpRecorder, decode, hanim_pose, vmc_frames

pytestmark = pytest.mark.realtime

FPS = 60.0


@pytest.fixture(scope="module")
def live_run(jack_server, tmp_path_factory):
    """One daemon run: the first bars of the demo, replayed through JACK with a
    look-ahead longer than the piece (so no commit is ever forced)."""
    tmp = tmp_path_factory.mktemp("live")
    piece = first_bars(tmp)
    config = load_config()
    song = load_song(piece, melody=1, rhythm=2, config=config)
    params = SegmentParams.from_config(config).for_notes(song.notes)
    (tmp / "live.yaml").write_text(yaml.safe_dump({"segment": {"rho_ref": params.rho_ref}}))
    lookahead = PIECE_S + 2.0
    # kernel arrival stamps: the recorder's thread shares this process with
    # play()'s pacing, and its own wake-up must not count as the daemon's latency
    with KernelStampedRecorder() as vmc, KernelStampedRecorder() as osc:
        daemon = DaemonProcess(
            "--virtual", "e2e", "--api", "jack", "--melody", "1", "--rhythm", "2",
            "--bpm", str(BPM), "--lookahead", str(lookahead), "--fps", str(FPS),
            "--vmc", f"127.0.0.1:{vmc.port}", "--osc", f"127.0.0.1:{osc.port}",
            "--no-control", "--config", str(tmp / "live.yaml"), tmp_path=tmp).start()
        try:
            port_name = daemon.wait_for_port("e2e")
            time.sleep(0.5)
            assert daemon.proc.poll() is None, daemon.stderr()
            events = schedule(read_midi(piece))
            with open_output(port_name, api="jack", virtual=False) as out:
                report = play(events, out.send, lead_s=0.3)
            # Let the avatar finish the piece a look-ahead later, then stop it.
            time.sleep(lookahead + 1.5)
        finally:
            exit_s = daemon.stop(signal.SIGTERM)
    return {"song": song, "params": params, "config": config, "report": report,
            "vmc": vmc.datagrams, "osc": osc.datagrams, "daemon": daemon,
            "stats": daemon.stats(), "lookahead": lookahead, "exit_s": exit_s}


@pytest.mark.jack
def test_frames_arrive_at_the_set_rate_and_in_vmc_shape(live_run):
    frames = vmc_frames(live_run["vmc"])
    assert len(frames) > FPS * 10
    times = np.array([t for t, _ in frames])
    steady = times[int(FPS):-int(FPS)]          # away from start-up and shutdown
    rate = (len(steady) - 1) / (steady[-1] - steady[0])
    assert rate == pytest.approx(FPS, rel=0.02)
    rig = load_rig("adult")
    bones = {b for b in rig.unity_bones if b}
    for _, messages in frames:
        addresses = [m[0] for m in messages]
        assert "/VMC/Ext/Root/Pos" in addresses and addresses[-1] == "/VMC/Ext/Blend/Apply"
        sent = {m[2][0] for m in messages if m[0] == "/VMC/Ext/Bone/Pos"}
        assert bones <= sent
        for address, tags, args in messages:
            assert "d" not in tags                  # float32 only
            if address.endswith("/Pos"):
                assert tags == "sfffffff"
                assert any(abs(v) > 1e-4 for v in args[1:4]) or address.endswith("Root/Pos")
    assert all(len(data) <= 1200 for _, data in live_run["vmc"])


@pytest.mark.jack
def test_no_commit_was_forced_and_the_daemon_exited_cleanly(live_run):
    stats = live_run["stats"]
    performer = stats["performers"][0]
    assert performer["segmenter"]["forced_commits"] == 0
    # every note of the file, and after it the rest that a long silence makes
    assert performer["notes"] in (len(live_run["song"].notes), len(live_run["song"].notes) + 1)
    assert stats["thread_failures"] == 0
    assert stopped_in_time(live_run["daemon"], live_run["exit_s"])
    assert live_run["daemon"].proc.returncode == 0


@pytest.mark.jack
def test_motion_received_equals_the_offline_render(live_run):
    song, params, config = live_run["song"], live_run["params"], live_run["config"]
    rig = load_rig("adult")
    segments = segment_notes(song.notes, params)
    offline = render_song(segments, rig, MotionParams.from_config(config),
                          song.duration_s + 2.0, 240.0)
    wrist = rig.index("r_wrist")
    t0 = live_run["report"].t0
    lookahead = live_run["lookahead"]
    errors, shifts, when = [], [], []
    for arrival, messages in vmc_frames(live_run["vmc"]):
        file_t = arrival - lookahead - t0        # when this frame's music was played
        # (after the last onset the live run goes on into the silence the file ends with)
        if not 0.5 <= file_t <= song.notes[-1].onset_s:
            continue
        live = forward_kinematics(rig, hanim_pose(rig, messages)).positions[wrist]
        # within a frame's timing: the best match among offline frames +-1 frame
        k = int(round(file_t * 240.0))
        window = offline.positions[max(0, k - 6):k + 3, wrist]
        d = np.linalg.norm(window - live, axis=1)
        errors.append(d.min())
        when.append(file_t)
        shifts.append(np.argmin(d) + max(0, k - 6) - k)
    errors = np.array(errors)
    assert len(errors) > 400
    assert np.percentile(errors, 99) < 0.005 and errors.max() < 0.02, (
        f"median {np.median(errors):.4f} p99 {np.percentile(errors, 99):.4f} max {errors.max():.4f} "
        f"at file time {when[int(np.argmax(errors))]:.3f} s")


@pytest.mark.jack
def test_a_note_reaches_the_output_one_lookahead_after_it_arrived(live_run):
    song = live_run["song"]
    t0 = live_run["report"].t0
    lookahead = live_run["lookahead"]
    notes = [(t, m[2]) for t, data in live_run["osc"] for m in decode(data)
             if m[0] == "/live/note"]
    pitched = [n for n in song.notes if not n.is_rest]
    assert [args[0] for _, args in notes] == [n.pitch for n in pitched]
    lat = np.array([t - (t0 + n.onset_s) for (t, _), n in zip(notes, pitched, strict=True)])
    frame = 1.0 / FPS
    # one look-ahead after it was sent, within one frame at the median (JACK's
    # transport, up to a 5.3 ms period, included): cues go out at their own
    # time, not with a frame. A loaded 2-core machine (the suite's parallel
    # workers beside) wakes the sink's thread late now and then (26 ms at p95
    # seen): p95 within two frames, the worst within four (a cue sent with a
    # frame would be late by a frame at the median)
    assert lat.min() >= lookahead - 0.001
    message = f"latency {lat.min():.4f}..{lat.max():.4f} median {np.median(lat):.4f}"
    assert np.median(lat) <= lookahead + frame, message
    assert np.percentile(lat, 95) <= lookahead + 2 * frame, message
    assert lat.max() <= lookahead + 4 * frame, message


@pytest.mark.jack
def test_once_oscdump_receives_the_plain_osc_stream(jack_server, tmp_path):
    import shutil
    import socket
    import subprocess
    assert shutil.which("oscdump"), "liblo-tools (oscdump) is installed by tests/setup.sh"
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    dump_path = tmp_path / "oscdump.txt"
    dump_file = dump_path.open("w")
    # to a file, not a pipe: a full pipe would block oscdump and lose datagrams
    dump = subprocess.Popen(["oscdump", "-L", str(port)], stdout=dump_file)
    try:
        time.sleep(0.3)
        reel = Path(__file__).parent / "data/midi/permissive/folk_reel_sally_gardens_cre.mid"
        daemon = DaemonProcess(str(reel), "--no-vmc", "--osc", f"127.0.0.1:{port}",
                               "--no-control", "--lookahead", "1.0", tmp_path=tmp_path).start()
        # until the first notes were cued (start-up takes seconds on a loaded machine)
        wait_until(lambda: "/live/note" in dump_path.read_text(), timeout=40.0, step=0.25)
        time.sleep(0.5)
        assert stopped_in_time(daemon, daemon.stop())
    finally:
        dump.terminate()
        dump.wait(5)
        dump_file.close()
    lines = dump_path.read_text().splitlines()
    assert any("/live/joint/r_elbow" in ln for ln in lines)
    # oscdump prints "<timetag> <address> <types> <args...>"
    assert any("/live/note" in ln.split()[:2] for ln in lines if ln.strip())


def _osc(address, *args):
    from pythonosc.osc_message_builder import OscMessageBuilder
    b = OscMessageBuilder(address)
    for a in args:
        b.add_arg(a)
    return b.build().dgram


def _angle_deg(q):
    return math.degrees(2 * math.acos(min(1.0, abs(q[3]))))


@pytest.mark.jack
def test_thru_and_live_parameter_changes_through_the_running_daemon(jack_server, tmp_path):
    """MIDI thru arrives one look-ahead after the input; OSC control changes
    apply from the next segment, and refused ones change nothing."""
    import socket

    from live.midi.polled_input import open_input
    piece = first_bars(tmp_path)
    lookahead = 1.0
    control_port = _free_udp_port()
    xruns_before = jack_server.xruns()
    with UdpRecorder() as vmc, open_input(virtual_name="thru-sink", api="jack") as sink:
        daemon = DaemonProcess(
            "--virtual", "ctl", "--api", "jack", "--melody", "1", "--rhythm", "2",
            "--bpm", str(BPM), "--lookahead", str(lookahead), "--vmc", f"127.0.0.1:{vmc.port}",
            "--midi-out", sink.name, "--control", f"127.0.0.1:{control_port}", tmp_path=tmp_path)
        daemon.start()
        try:
            port_name = daemon.wait_for_port(":ctl")
            time.sleep(0.5)
            # a daemon that quit its start-up after its input opened took the port with it
            assert daemon.proc.poll() is None, daemon.stderr()
            events = schedule(read_midi(piece))
            changed_at = []

            def control():
                out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                # (and the idle, whose weight shift takes a torso with nothing to do)
                for dgram in (_osc("/live/param/nod_deg", 0.0), _osc("/live/param/sway_deg", 0.0),
                              _osc("/live/param/idle", 0.0),
                              _osc("/live/param/w1", 1000.0), _osc("/live/param/vmc.port", 1.0)):
                    out.sendto(dgram, ("127.0.0.1", control_port))
                changed_at.append(time.perf_counter())
                out.close()

            with open_output(port_name, api="jack", virtual=False) as out:
                timer = threading.Timer(6.3, control)   # after the first two segments were planned
                timer.start()
                report = play(events, out.send, lead_s=0.3)
                timer.join()
            time.sleep(lookahead + 1.5)
        finally:
            daemon.stop(signal.SIGTERM)
        arrivals = sink.queue.drain()
    stats = daemon.stats()
    assert stats["changes"] == 3 and stats["refused_changes"] == 2, stats
    assert "w1 = 1000.0: must be a number in [0.0, 100.0]" in daemon.stderr()

    # thru: every note_on sent comes back one look-ahead later (two JACK hops)
    sent = [(report.t0 + t, m) for t, m in events if m.type == "note_on" and m.velocity > 0]
    back = [(a.time, a.message) for a in arrivals if a.message.type == "note_on"
            and a.message.velocity > 0]
    lags = []
    used = set()
    for t_sent, msg in sent:   # the first unused arrival of the same note after it was sent
        for k, (t_back, m) in enumerate(back):
            if k not in used and (m.note, m.channel) == (msg.note, msg.channel) and t_back > t_sent:
                used.add(k)
                lags.append(t_back - t_sent - lookahead)
                break
    lags = np.array(lags)
    # JACK drops MIDI only in an xrun (tests/support/jack.py counts them in the server log)
    allowed = 1 if jack_server.xruns() == xruns_before else max(3, len(sent) // 5)
    assert len(lags) >= len(sent) - allowed, (len(lags), len(sent), jack_server.xruns())
    # the change: nods and sway before it, none in segments planned after it
    rig = load_rig("adult")
    head = rig.unity_bones[rig.index("skullbase")]
    spine = rig.unity_bones[rig.index("vl5")]
    hips = rig.unity_bones[rig.index("sacroiliac")]
    t0 = report.t0
    before, after = [], []
    for arrival, messages in vmc_frames(vmc.datagrams):
        file_t = arrival - lookahead - t0
        bones = {m[2][0]: m[2][4:8] for m in messages if m[0] == "/VMC/Ext/Bone/Pos"}
        # the sway is the torso's turn: Hips then Spine (the hips roll a little
        # with the weight on one leg, and the spine undoes it, docs/DESIGN.md §5.3)
        torso = (Rotation.from_quat(bones[hips]) * Rotation.from_quat(bones[spine])).as_quat()
        angles = (_angle_deg(bones[head]), _angle_deg(torso))
        if 3.7 <= file_t <= 8.0:          # segments 1-2, planned before the change
            before.append(angles)
        elif 9.0 <= file_t <= 9.8:        # segment 3, planned after it
            after.append(angles)
    before, after = np.array(before), np.array(after)
    assert before[:, 0].max() > 1.0 and before[:, 1].max() > 0.5     # nodding and swaying
    assert after[:, 0].max() < 0.05 and after[:, 1].max() < 0.05     # still


def _free_udp_port():
    import socket
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port
