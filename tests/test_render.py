"""``live-motion render``: BVH, JSON trace and plot from the command line."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from bvh import Bvh

from live.body.rigs import load_rig
from live.cli import main
from tests.support.motion_support import PIECES, song


@pytest.fixture(scope="module")
def demo_render(tmp_path_factory):
    out = tmp_path_factory.mktemp("render")
    code = main(["render", "demo", "-o", str(out / "demo.bvh"), "--json", str(out / "demo.json"),
                 "--plot", str(out / "demo.png"), "--fps", "30"])
    assert code == 0
    return out


def test_bvh_parses_with_an_independent_parser_and_has_duration_x_fps_frames(demo_render):
    s, _ = song("demo")
    rig = load_rig("adult")
    doc = Bvh((demo_render / "demo.bvh").read_text())
    assert doc.nframes == round(s.duration_s * 30)
    assert doc.frame_time == pytest.approx(1 / 30)
    assert doc.get_joints_names() == sorted(rig.joints, key=doc.get_joints_names().index)
    assert set(doc.get_joints_names()) == set(rig.joints)
    assert doc.joint_channels("HumanoidRoot")[:3] == ["Xposition", "Yposition", "Zposition"]
    assert doc.joint_channels("r_elbow") == ["Zrotation", "Xrotation", "Yrotation"]
    assert len(doc.frames[0]) == 6 + 3 * (len(rig.joints) - 1)


def test_json_has_the_segment_report_and_per_frame_motion(demo_render):
    s, segs = song("demo")
    doc = json.loads((demo_render / "demo.json").read_text())
    for key in ("file", "melody_channel", "rhythm_channel", "notes", "segments", "total_cost",
                "params"):
        assert key in doc
    assert len(doc["segments"]) == len(segs)
    assert doc["fps"] == 30 and doc["rig"] == "adult"
    assert doc["frames"] == round(s.duration_s * 30)
    for key in ("right_wrist", "left_wrist", "head"):
        a = np.array(doc[key])
        assert a.shape == (doc["frames"], 3) and np.all(np.isfinite(a))
    kinds = {k["kind"] for k in doc["keyframes"]}
    assert kinds <= {"beat", "rest", "regular"} and "beat" in kinds
    assert len(doc["keyframes"]) == len(s.notes)
    assert [k["note_index"] for k in doc["keyframes"]] == list(range(len(s.notes)))
    dirs = [w["direction"] for w in doc["sweeps"]]
    assert all(a == -b for a, b in zip(dirs, dirs[1:], strict=False))


def test_json_wrist_is_forward_kinematics_of_the_written_motion(demo_render):
    """The trace's right wrist at an onset sits where the keyframe says."""
    doc = json.loads((demo_render / "demo.json").read_text())
    rw = np.array(doc["right_wrist"])
    for k in doc["keyframes"][5:40]:
        frame = k["t"] * doc["fps"]
        if abs(frame - round(frame)) < 1e-6:
            assert np.allclose(rw[round(frame)], [k["x"], k["y"], k["z"]], atol=1e-4)


def test_plot_is_a_png(demo_render):
    assert (demo_render / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_default_output_name_rig_and_preset(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", PIECES["reel"], "--rig", "child", "--preset", "country"]) == 0
    out = capsys.readouterr().out
    assert "preset country" in out and "rig child" in out
    bvh = tmp_path / "folk_reel_sally_gardens_cre.bvh"
    assert Bvh(bvh.read_text()).nframes == round(song("reel")[0].duration_s * 60)


@pytest.mark.parametrize("argv,message", [
    (["render", "demo", "--preset", "nope"], "unknown preset 'nope'"),
    (["render", "demo", "--rig", "giant"], "unknown rig 'giant'"),
    (["render", "missing.mid"], "missing.mid"),
])
def test_errors_are_one_line(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def bvh_world_positions(doc: Bvh) -> tuple[list[str], np.ndarray]:
    """Joint positions (frames, joints, 3) straight from a BVH file, with its own
    hierarchy and ZXY Euler channels: nothing of live.body.rig or live.body.ik involved."""
    from scipy.spatial.transform import Rotation
    names = doc.get_joints_names()
    frames = np.array(doc.frames, dtype=float)
    n = len(frames)
    rot = [None] * len(names)
    pos = np.zeros((n, len(names), 3))
    col = 0
    for j, name in enumerate(names):
        channels = doc.joint_channels(name)
        values = frames[:, col:col + len(channels)]
        col += len(channels)
        local = Rotation.from_euler("ZXY", values[:, -3:], degrees=True)
        parent = doc.joint_parent_index(name)
        if parent < 0:
            pos[:, j] = values[:, :3]
            rot[j] = local
        else:
            pos[:, j] = pos[:, parent] + rot[parent].apply(np.asarray(doc.joint_offset(name)))
            rot[j] = rot[parent] * local
    return names, pos


def test_acceptance_properties_hold_on_the_bvh_file_itself(tmp_path):
    """docs/DESIGN.md §4.8's properties checked from outside: a 240 fps BVH, frames
    nearest each onset, as a tool reading only the files would see them."""
    fps = 240
    bvh_path, json_path = tmp_path / "demo.bvh", tmp_path / "demo.json"
    assert main(["render", "demo", "--fps", str(fps), "-o", str(bvh_path),
                 "--json", str(json_path)]) == 0
    doc = json.loads(json_path.read_text())
    names, pos = bvh_world_positions(Bvh(bvh_path.read_text()))
    wrist, shoulder = pos[:, names.index("r_wrist")], pos[:, names.index("r_shoulder")]
    assert np.allclose(wrist, np.array(doc["right_wrist"]), atol=2e-5)
    rig = load_rig("adult")
    assert np.linalg.norm(wrist - shoulder, axis=1).max() <= \
        rig.arm_length("right") * doc["motion"]["reach_factor"] + 1e-4
    notes = doc["notes"]
    frame_of = lambda t: min(len(wrist) - 1, round(t * fps))  # noqa: E731
    for seg in doc["segments"]:
        idx = [k for k in range(seg["start"], seg["end"]) if notes[k]["pitch"] is not None]
        y = {k: wrist[frame_of(notes[k]["onset_s"]), 1] for k in idx}
        for a in idx:
            for b in idx:
                if notes[a]["pitch"] > notes[b]["pitch"]:
                    assert y[a] > y[b], (seg, a, b)
    speed = np.linalg.norm(np.diff(wrist, axis=0), axis=1) * fps
    stops = 0
    for n in notes:
        if not n["is_beat"]:
            continue
        f = int(np.ceil(n["onset_s"] * fps - 1e-9))     # the first frame at or after the beat
        before = speed[max(0, f - 12):max(0, f - 1)]
        if f + 1 >= len(speed) or before.size == 0 or before.max() < 0.05:
            continue
        assert speed[f] <= 0.2 * before.max()
        stops += 1
    assert stops > 50
    x = lambda t: wrist[frame_of(t), 0]  # noqa: E731
    signs = [np.sign(x(w["end_s"]) - x(w["start_s"])) for w in doc["sweeps"]]
    assert all(a == -b for a, b in zip(signs, signs[1:], strict=False))


@pytest.mark.display
def test_render_writes_a_video_with_sound_of_the_right_length(tmp_path):
    """`render --video --audio`, run as a user runs it: ffprobe finds duration x fps
    frames of H.264 and an audio track as long."""
    import subprocess
    import sys
    from pathlib import Path
    piece = Path(__file__).parent / "data/midi/badinput/jazzsoft_test-note-on-velocity.mid"
    out = tmp_path / "clip.mp4"
    done = subprocess.run([sys.executable, "-m", "live", "render", str(piece), "-o",
                           str(tmp_path / "clip.bvh"), "--fps", "12", "--video", str(out),
                           "--audio", "--video-size", "320x240"],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    probe = subprocess.run(["ffprobe", "-v", "error", "-show_entries",
                            "stream=codec_type,codec_name,nb_frames,duration", "-of", "json",
                            str(out)], capture_output=True, text=True, check=True)
    streams = {s["codec_type"]: s for s in json.loads(probe.stdout)["streams"]}
    frames = Bvh((tmp_path / "clip.bvh").read_text()).nframes
    assert streams["video"]["codec_name"] == "h264"
    assert int(streams["video"]["nb_frames"]) == frames
    assert float(streams["audio"]["duration"]) == pytest.approx(frames / 12, abs=0.15)


def test_plot_without_matplotlib_is_one_line(tmp_path):
    """matplotlib is an optional extra: without it --plot is refused in one
    line naming the install command, before any rendering."""
    code = ("import sys; sys.modules['matplotlib'] = None\n"
            "from live.cli import main\n"
            f"sys.exit(main(['render', 'demo', '-o', {str(tmp_path / 'x.bvh')!r}, "
            f"'--plot', {str(tmp_path / 'x.png')!r}]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "live-motion[plot]" in lines[0], done.stderr
    assert not (tmp_path / "x.bvh").exists()


def test_json_reports_what_the_contact_checks_did(demo_render):
    doc = json.loads((demo_render / "demo.json").read_text())
    contact = doc["contact"]
    assert contact["frames_penetrating_1cm"] == 0 and contact["max_penetration_m"] < 0.01
    assert contact["moved_keyframes"] >= 0
    # the demo's sweep crosses in front of the chest: the right elbow is swung out there
    assert 0 < contact["elbow_turned_frames"]["right"] < doc["frames"]
