"""Video export for real: frames drawn with headless EGL, H.264 by ffmpeg,
sound by fluidsynth; checked from outside with ffprobe. Short and small
clips (2 s at 30 fps, 320x240) keep it quick."""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from live.body.rigs import load_rig
from live.config.loader import load_config
from live.view.demo import swing_poses
from live.view.video import VideoError, add_video_arguments, export_video, wants_video

FPS = 30.0
FRAMES = 60


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_video_arguments(parser)
    return parser.parse_args(list(argv))


@pytest.fixture(scope="module")
def clip():
    from live.midi.song import load_song
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams
    config = load_config()
    song = load_song("demo", config=config)
    segments = segment_notes(song.notes, SegmentParams.from_config(config).for_notes(song.notes))
    rig = load_rig("adult")
    return config, song, segments, rig, swing_poses(rig, np.arange(FRAMES) / FPS)


def ffprobe(path: Path) -> dict:
    done = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries",
                           "stream=codec_type,codec_name,width,height,nb_read_frames,duration,"
                           "r_frame_rate,pix_fmt", "-of", "json", str(path)],
                          capture_output=True, text=True, check=True, timeout=60)
    return {s["codec_type"]: s for s in json.loads(done.stdout)["streams"]}


needs_ffmpeg = pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg not installed")


@pytest.mark.display
@needs_ffmpeg
def test_mp4_has_the_expected_duration_and_frame_count(tmp_path, clip):
    config, song, segments, rig, poses = clip
    out = tmp_path / "clip.mp4"
    args = parse("--video", str(out), "--video-size", "320x240")
    assert wants_video(args)
    lines = export_video(args, song, rig, poses, FPS, config=config, segments=segments)
    assert lines == [f"wrote {out} (60 frames, 320x240 at 30 fps, 2.00 s)"]
    v = ffprobe(out)["video"]
    assert (v["codec_name"], v["width"], v["height"], v["pix_fmt"]) == ("h264", 320, 240, "yuv420p")
    assert int(v["nb_read_frames"]) == FRAMES
    assert v["r_frame_rate"] == "30/1"
    assert float(v["duration"]) == pytest.approx(FRAMES / FPS, abs=1e-3)


@pytest.mark.display
@needs_ffmpeg
@pytest.mark.skipif(shutil.which("fluidsynth") is None, reason="fluidsynth not installed")
def test_audio_is_muxed_alongside_and_as_long(tmp_path, clip):
    config, song, segments, rig, poses = clip
    out = tmp_path / "sound.mp4"
    export_video(parse("--video", str(out), "--audio", "--video-size", "320x240"),
                 song, rig, poses, FPS, config=config, segments=segments)
    streams = ffprobe(out)
    assert int(streams["video"]["nb_read_frames"]) == FRAMES
    assert streams["audio"]["codec_name"] == "aac"
    # -shortest: the sound stops with the picture (to an AAC frame, ~23 ms)
    assert float(streams["audio"]["duration"]) == pytest.approx(FRAMES / FPS, abs=0.05)


@pytest.mark.display
def test_frames_writes_one_png_per_frame(tmp_path, clip):
    config, song, segments, rig, poses = clip
    out = tmp_path / "frames"
    lines = export_video(parse("--frames", str(out), "--video-size", "320x240", "--video-hud"),
                         song, rig, _first(poses, 12), FPS,
                         config=config, segments=segments)
    files = sorted(out.glob("frame-*.png"))
    assert [f.name for f in files] == [f"frame-{i:06d}.png" for i in range(12)]
    assert lines == [f"wrote 12 PNG frames to {out}"]
    from PIL import Image
    first = np.asarray(Image.open(files[0]).convert("RGB"))
    assert first.shape == (240, 320, 3) and first.std() > 10


def _first(poses, n):
    from live.body.rig import Pose
    return Pose(poses.root_position[:n], poses.rotations[:n])


@pytest.mark.parametrize("argv, needle", [
    (("--frames", "x", "--video-size", "321x240"), "must be even"),
    (("--frames", "x", "--video-size", "big"), "wants WxH"),
    (("--frames", "x", "--audio"), "--audio needs --video"),
    (("--video", "x.mp4", "--audio", "--soundfont", "/nonexistent.sf2"), "no such SoundFont"),
])
def test_bad_requests_are_one_line_before_drawing(tmp_path, clip, argv, needle, monkeypatch):
    config, song, segments, rig, poses = clip
    monkeypatch.chdir(tmp_path)
    with pytest.raises(VideoError, match=needle) as info:
        export_video(parse(*argv), song, rig, poses, FPS, config=config)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "x.mp4").exists()


def test_missing_tools_say_what_to_install(tmp_path, clip, monkeypatch):
    config, song, segments, rig, poses = clip
    true = shutil.which("true") or "/bin/true"
    monkeypatch.setenv("PATH", str(tmp_path))         # no ffmpeg, no fluidsynth here
    with pytest.raises(VideoError, match=r"ffmpeg not found: install it \(apt-get install ffmpeg\)"):
        export_video(parse("--video", str(tmp_path / "a.mp4")), song, rig, poses, FPS)
    shutil.copy(true, tmp_path / "ffmpeg")           # an "ffmpeg", so the audio check is next
    with pytest.raises(VideoError, match="fluidsynth not found: install it .*timgm6mb-soundfont"):
        export_video(parse("--video", str(tmp_path / "a.mp4"), "--audio"), song, rig, poses, FPS)
