"""Video export of a rendered song: the avatar view drawn headless (EGL),
frame by frame, into a PNG sequence (``--frames DIR``) and/or an H.264 MP4
(``--video OUT.mp4``, raw RGB piped to ffmpeg), with the MIDI rendered to
sound by fluidsynth and muxed in sync (``--audio``).

The render command calls ``check_video(args, song, config)`` early (so a
missing tool is reported before the render), then, once it has the poses::

    if wants_video(args):
        for line in export_video(args, song, rig, poses, fps, config=config,
                                 segments=segments):
            print(line)

Frame ``i`` shows song time ``start_s + i / fps``; the audio is the MIDI
file from its time 0, shifted by the same ``start_s``, so picture and sound
agree. Missing tools are one-line ``VideoError``s saying what to install,
raised before any frame is drawn.
"""
from __future__ import annotations

import argparse
import contextlib
import glob
import logging
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from live.body.rig import Pose, Rig
from live.config.loader import check_value
from live.config.sections import ViewSection
from live.errors import ConfigError, LiveMotionError

log = logging.getLogger(__name__)

SOUNDFONTS = (  # Debian's timgm6mb-soundfont first: small, and what the setup installs
    "/usr/share/sounds/sf2/TimGM6mb.sf2",
    "/usr/share/sounds/sf2/default-GM.sf2",
    "/usr/share/sounds/sf2/FluidR3_GM.sf2",
    "/usr/share/soundfonts/default.sf2",
    "/usr/share/soundfonts/FluidR3_GM.sf2",
)
SAMPLE_RATE = 44100


class VideoError(LiveMotionError, RuntimeError):
    """Video export cannot run or failed; the message says why in one line."""


def add_video_arguments(parser: argparse.ArgumentParser, *,
                        output_file: Callable[[str], str] = str,
                        output_folder: Callable[[str], str] = str,
                        input_file: Callable[[str], str] = str,
                        size: Callable[[str], Any] = str) -> None:
    """The video flags; a command passes its argparse checks of paths and of
    a size (``WxH`` text or a (width, height) pair), else they are read as text
    and checked by ``check_video``."""
    g = parser.add_argument_group("video (drawn offscreen with EGL; no display needed)")
    g.add_argument("--video", type=output_file, metavar="OUT.mp4",
                   help="write an H.264 video of the avatar view (needs ffmpeg)")
    g.add_argument("--frames", type=output_folder, metavar="DIR",
                   help="write one PNG per frame into DIR (frame-000000.png, ...)")
    g.add_argument("--audio", action="store_true",
                   help="with --video: render the MIDI with fluidsynth and mux it in sync")
    g.add_argument("--video-size", type=size, metavar="WxH",
                   help="frame size, even numbers (default: view.video_width x video_height)")
    g.add_argument("--soundfont", type=input_file, metavar="FILE.sf2",
                   help=f"SoundFont for --audio (default: {SOUNDFONTS[0]} if installed)")
    g.add_argument("--video-hud", action=argparse.BooleanOptionalAction, default=None,
                   help="draw the HUD into the frames (default: view.video_hud)")


def wants_video(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "video", None) or getattr(args, "frames", None))


# --- checks, before anything is drawn ----------------------------------------

def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise VideoError(f"--video-size wants WxH, like 1280x720, not {text!r}") from None
    check_size(w, h)
    return w, h


def check_size(width: int, height: int) -> None:
    try:
        check_value("view.video_width", width)
        check_value("view.video_height", height)
    except ConfigError as err:
        raise VideoError(f"video size {width}x{height}: out of range ({err})") from None
    if width % 2 or height % 2:
        # H.264 in yuv420p halves the chroma planes: odd sizes cannot be encoded
        raise VideoError(f"video size {width}x{height}: width and height must be even")


def find_tool(name: str, install: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise VideoError(f"{name} not found: install it ({install})")
    return path


def find_soundfont(explicit: str | None) -> Path:
    if explicit:
        path = Path(explicit)
        try:
            if path.is_file():
                return path
        except OSError as err:       # a name too long, say
            raise VideoError(f"--soundfont {path}: {err.strerror or err}") from None
        raise VideoError(f"{path}: no such SoundFont file")
    for candidate in (*SOUNDFONTS, *sorted(glob.glob("/usr/share/sounds/sf2/*.sf2"))):
        if Path(candidate).is_file():
            return Path(candidate)
    raise VideoError("no SoundFont found for --audio: install timgm6mb-soundfont "
                     "(apt-get install timgm6mb-soundfont) or pass --soundfont FILE.sf2")


def midi_file_of(song: Any) -> Path:
    from live.midi.song import resolve_path
    path = resolve_path(song.path)
    if not path.is_file():
        raise VideoError(f"--audio needs the song's MIDI file, and {song.path!r} is not one")
    return path


def check_video(args: argparse.Namespace, song: Any, config: Mapping[str, Any] | None = None
                ) -> tuple[int, int, str | None, tuple[str, Path, Path] | None]:
    """Everything the export needs, checked before any work: the size, ffmpeg,
    and for ``--audio`` fluidsynth, a SoundFont and the MIDI file. Returns
    (width, height, ffmpeg, (fluidsynth, soundfont, midi) or None); raises a
    one-line VideoError. A command may call it before its own rendering."""
    view_cfg = ViewSection.from_config(config)
    if args.audio and not args.video:
        raise VideoError("--audio needs --video OUT.mp4 (a PNG sequence has no sound track)")
    if isinstance(args.video_size, str):
        width, height = parse_size(args.video_size)
    elif args.video_size:
        width, height = args.video_size
        check_size(width, height)
    else:
        width, height = view_cfg.video_width, view_cfg.video_height
        check_size(width, height)
    ffmpeg = find_tool("ffmpeg", "apt-get install ffmpeg") if args.video else None
    audio_src = None
    if args.audio:
        fluidsynth = find_tool("fluidsynth", "apt-get install fluidsynth timgm6mb-soundfont")
        audio_src = (fluidsynth, find_soundfont(args.soundfont), midi_file_of(song))
    elif args.soundfont:
        find_soundfont(args.soundfont)     # given for nothing, but wrong all the same
    return width, height, ffmpeg, audio_src


# --- the work ---------------------------------------------------------------

def export_video(args: argparse.Namespace, song: Any, rig: Rig, poses: Pose, fps: float, *,
                 config: Mapping[str, Any] | None = None, segments: Sequence[Any] = (),
                 start_s: float = 0.0, params: Sequence[Any] = (),
                 faces: Any = None) -> list[str]:
    """Draw every frame of ``poses`` (F frames at ``fps``) and write what
    ``args`` asks for; ``faces`` (F, 7): each frame's face (``piece_faces``). ``segments`` (``live.segmentation.dp.Segment``, note indices
    into ``song.notes``) place the boundary markers and bound the planned
    path. Returns one line per file written, for the command to print."""
    view_cfg = ViewSection.from_config(config)
    if not poses.shape or len(poses) == 0:
        raise VideoError("no frames to export")
    width, height, ffmpeg, audio_src = check_video(args, song, config)
    frames_dir = Path(args.frames) if args.frames else None
    if frames_dir is not None:
        try:
            frames_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise VideoError(f"{frames_dir}: cannot create ({err.strerror or err})") from None
    hud = view_cfg.video_hud if args.video_hud is None else args.video_hud

    report = []
    with tempfile.TemporaryDirectory(prefix="live-motion-video-") as tmp:
        wav = None
        if audio_src is not None:
            wav = render_audio(*audio_src, Path(tmp) / "audio.wav")
        encoder = (Encoder(ffmpeg, Path(args.video), width, height, fps,
                           crf=view_cfg.video_crf, audio=wav, audio_start_s=start_s)
                   if ffmpeg is not None else None)
        try:
            count = _draw_frames(song, rig, poses, fps, width, height, config, segments, start_s,
                                 params, bool(hud), view_cfg.video_samples,
                                 encoder, frames_dir, faces)
        except BaseException:
            if encoder is not None:
                encoder.abort()
            raise
        if encoder is not None:
            encoder.finish()
            report.append(f"wrote {args.video} ({count} frames, {width}x{height} at {fps:g} fps, "
                          f"{count / fps:.2f} s{', with audio' if wav else ''})")
    if frames_dir is not None:
        report.append(f"wrote {count} PNG frames to {frames_dir}")
    return report


def _draw_frames(song: Any, rig: Rig, poses: Pose, fps: float, width: int, height: int,
                 config: Mapping[str, Any] | None, segments: Sequence[Any], start_s: float,
                 params: Sequence[Any], hud: bool, samples: int, encoder: Encoder | None,
                 frames_dir: Path | None, faces: Any = None) -> int:
    from live.view.clip import clip_states
    from live.view.offscreen import Offscreen, save_png

    notes = tuple(getattr(song, "notes", ()) or ())
    boundaries = [notes[s.start].onset_s for s in segments if 0 <= s.start < len(notes)]
    beats = [n.onset_s for n in notes if n.is_beat]
    trail_s = ViewSection.from_config(config).trail_s
    states = clip_states(rig, poses, fps, start_s=start_s, boundaries_s=boundaries,
                         beats_s=beats, trail_s=trail_s,
                         tempo_bpm=getattr(song, "tempo_bpm", None), params=params,
                         faces=faces)
    total = len(poses)
    count = 0
    with Offscreen(width, height, config=config, samples=samples, hud=hud) as off:
        for i, state in enumerate(states):
            rgb = off.render(state)
            if encoder is not None:
                encoder.write(rgb)
            if frames_dir is not None:
                # compress_level 1: PNGs of flat-shaded frames stay small, and level 6 is 5x slower
                save_png(frames_dir / f"frame-{i:06d}.png", rgb, compress_level=1)
            count += 1
            if count % max(1, total // 10) == 0:
                log.info("video: %d/%d frames", count, total)
    return count


def render_audio(fluidsynth: str, soundfont: Path, midi: Path, out: Path) -> Path:
    """The MIDI file rendered to a WAV by fluidsynth (no audio device needed)."""
    cmd = [fluidsynth, "-ni", "-q", "-T", "wav", "-F", str(out), "-r", str(SAMPLE_RATE),
           str(soundfont), str(midi)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    except subprocess.TimeoutExpired:
        raise VideoError(f"fluidsynth took over 10 minutes rendering {midi}") from None
    if done.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
        raise VideoError(f"fluidsynth could not render {midi}: {_last_line(done.stderr or done.stdout)}")
    return out


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in (text or "").splitlines() if ln.strip()]
    return lines[-1] if lines else "no message"


class Encoder:
    """ffmpeg reading raw RGB frames on stdin, encoding H.264 (yuv420p, which
    every player takes), optionally muxing a WAV shifted by ``audio_start_s``."""

    def __init__(self, ffmpeg: str, out: Path, width: int, height: int, fps: float, *,
                 crf: int = 20, audio: Path | None = None, audio_start_s: float = 0.0) -> None:
        self.out = out
        self.shape = (height, width, 3)
        cmd = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
               "-r", f"{fps:g}", "-i", "-"]
        if audio is not None:
            # frame 0 is song time audio_start_s: skip that much audio (or delay it)
            if audio_start_s >= 0:
                cmd += ["-ss", f"{audio_start_s:.6f}", "-i", str(audio)]
            else:
                cmd += ["-itsoffset", f"{-audio_start_s:.6f}", "-i", str(audio)]
            cmd += ["-map", "0:v", "-map", "1:a", "-c:a", "aac", "-b:a", "192k", "-shortest"]
        cmd += ["-c:v", "libx264", "-preset", "veryfast", "-crf", str(crf),
                "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(out)]
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE)
        except OSError as err:
            raise VideoError(f"cannot start ffmpeg for {out}: {err.strerror or err}") from None
        assert self.proc.stdin is not None and self.proc.stderr is not None  # both PIPE
        self.stdin, self.stderr = self.proc.stdin, self.proc.stderr

    def write(self, rgb: Any) -> None:
        if rgb.shape != self.shape:
            raise VideoError(f"frame of shape {rgb.shape}, expected {self.shape}")
        try:
            self.stdin.write(rgb.tobytes())
        except BrokenPipeError:
            raise VideoError(f"ffmpeg stopped writing {self.out}: {self._error()}") from None

    def _error(self) -> str:
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        return _last_line(self.stderr.read().decode("utf-8", "replace"))

    def finish(self) -> None:
        with contextlib.suppress(BrokenPipeError):   # ffmpeg's own error is read below
            self.stdin.close()
        code = self.proc.wait()
        err = self.stderr.read().decode("utf-8", "replace")
        if code != 0:
            raise VideoError(f"ffmpeg failed writing {self.out}: {_last_line(err)}")

    def abort(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
