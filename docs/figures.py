"""Remake the pictures of docs/MOTION.md from the current code.

    python3 docs/figures.py               # every picture, into docs/
    python3 docs/figures.py styles long-silence
    python3 docs/figures.py --list

Each picture is one recipe below (FIGURES), made through the package's own
stages (load_song, segment_notes, plan_song, render_plan, the view's
offscreen renderer without its HUD), the same on every run. Needs the plot
extra (matplotlib) and, for the avatar frames, a GL that runs headless (EGL).
body-before.png and body-after.png are kept as they are (KEPT): a before and
after of the body volume, made from code that no longer exists.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:          # run as a file from anywhere in the checkout
    sys.path.insert(0, str(ROOT))

DOCS = ROOT / "docs"
MIDI = ROOT / "tests" / "data" / "midi" / "permissive"
BAND = MIDI / "rock_multitrack_with_drums_magenta.mid"
KEPT = ("body-before", "body-after")
FPS = 60.0
WINDOW = (8.0, 16.0)                   # the demo's passage in styles and e1-e2
TILE = (520, 600)                      # avatar frame, px: the upper body and the head


@dataclass(frozen=True)
class Piece:
    song: Any
    segments: tuple[Any, ...]
    rig: Any
    plan: Any


def planned(path: str | Path, preset: str | None = None, rig: str = "adult",
            midi: dict[str, Any] | None = None) -> Piece:
    """A MIDI file through the pipeline with the shipped config (``midi``
    overrides laid over its midi section, ``preset`` over its motion)."""
    from live.body.rigs import load_rig
    from live.config.loader import load_config
    from live.midi.song import load_song
    from live.motion.params import MotionParams
    from live.motion.planner import plan_song
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams

    config = load_config()
    config["midi"].update(midi or {})
    song = load_song(str(path), config=config)
    segments = tuple(segment_notes(song.notes,
                                   SegmentParams.from_config(config).for_notes(song.notes)))
    body = load_rig(rig)
    plan = plan_song(segments, body, MotionParams.from_config(config, preset=preset))
    return Piece(song, segments, body, plan)


def demo_file() -> Path:
    from live.midi.song import DEMO_FILE
    return Path(DEMO_FILE)


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def beats_in(piece: Piece, a: float, b: float) -> np.ndarray:
    t = np.array([n.onset_s for n in piece.song.notes if n.is_beat])
    return t[(t >= a) & (t <= b)]


def keyframes_in(piece: Piece, a: float, b: float):
    """(times, points, is_beat) of the plan's keyframes between ``a`` and ``b``."""
    from live.motion.keyframes import Kind
    times, points, beat = [], [], []
    for sp in piece.plan.plans:
        kf = sp.keyframes
        sel = (kf.times >= a) & (kf.times <= b)
        times.append(kf.times[sel])
        points.append(kf.points[sel])
        beat.append(kf.kinds[sel] == Kind.BEAT)
    return np.concatenate(times), np.concatenate(points), np.concatenate(beat)


def speed(points: np.ndarray, fps: float) -> np.ndarray:
    return np.linalg.norm(np.gradient(points, 1.0 / fps, axis=0), axis=1)


# --- avatar frames ----------------------------------------------------------

def camera(rig: Any, side: bool):
    """The upper body and the head, from the front (yaw 0) or the avatar's right."""
    from live.view.camera import OrbitCamera
    cam = OrbitCamera.framing(rig, upper_body=True)
    cam.yaw = -math.pi / 2 if side else 0.0
    cam.pitch = math.radians(4.0)
    return cam


def view_state(piece: Piece, t: float):
    """The ViewState at ``t``: the pose, its trail and the path ahead (1.5 s each way)."""
    from live.config.sections import ViewSection
    from live.render.offline import plan_faces, render_plan
    from live.view.clip import clip_states

    trail_s = ViewSection.from_config(None).trail_s
    t0 = max(0.0, t - trail_s)
    times = np.arange(round(t0 * FPS), round((t + 1.5) * FPS) + 1) / FPS
    rendered = render_plan(piece.plan, piece.rig, times)
    faces = plan_faces(piece.plan, piece.segments, piece.rig, times,
                       piece.plan.plans[0].params.variation_seed)
    bounds = [piece.song.notes[s.start].onset_s for s in piece.segments]
    index = int(round((t - times[0]) * FPS))
    for i, state in enumerate(clip_states(piece.rig, rendered.pose, FPS, start_s=float(times[0]),
                                          boundaries_s=bounds, trail_s=trail_s, faces=faces)):
        if i == index:
            return state
    raise ValueError(f"{t} s is past the plan")


def frames(shots: Sequence[tuple[Piece, float, bool]]) -> list[np.ndarray]:
    """One RGB image per (piece, time, side) through one offscreen context."""
    return drawn([(view_state(p, t), camera(p.rig, side)) for p, t, side in shots])


def drawn(states: Sequence[tuple[Any, Any]], size: tuple[int, int] = TILE) -> list[np.ndarray]:
    """One RGB image per (ViewState, camera), without the trail and the path
    (close-ups), through one offscreen context."""
    from live.view.offscreen import Offscreen
    with Offscreen(*size, hud=False) as off:
        return [off.render(state, cam) for state, cam in states]


def close_up(target: np.ndarray, distance: float, yaw: float, pitch: float = 0.0):
    """A camera ``distance`` from a point, ``yaw`` 0 in front of the avatar."""
    from live.view.camera import OrbitCamera
    return OrbitCamera(target=np.asarray(target, dtype=float), yaw=yaw,
                       pitch=math.radians(pitch), distance=distance)


def bare(state):
    """The state without its trail, path and boundary markers."""
    import dataclasses
    return dataclasses.replace(state, trail=None, path=None, boundaries=None)


def joint_at(state, name: str) -> np.ndarray:
    from live.body.rig import forward_kinematics
    return forward_kinematics(state.rig, state.pose).positions[state.rig.index(name)]


def frame_grid(out: Path, images: Sequence[np.ndarray], titles: Sequence[str], cols: int,
               suptitle: str, dpi: float = 100) -> None:
    plt = pyplot()
    rows = math.ceil(len(images) / cols)
    w, h = TILE
    fig, axes = plt.subplots(rows, cols, figsize=(cols * w / 130, rows * h / 130 + 0.5),
                             squeeze=False, layout="constrained")
    for ax in axes.ravel():
        ax.axis("off")
    for ax, rgb, title in zip(axes.ravel(), images, titles, strict=False):
        ax.imshow(rgb)
        ax.set_title(title, fontsize=15)
    fig.suptitle(suptitle, fontsize=16)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


# --- the recipes --------------------------------------------------------------

def styles(out: Path) -> None:
    """classical, country, jazz on 8-16 s of the demo: the wrist from the front
    coloured by speed with the beat keyframes; its speed, nod and sway under the beats."""
    from live.render.offline import render_plan
    plt = pyplot()
    from matplotlib.collections import LineCollection
    a, b = WINDOW
    t = np.arange(round(a * FPS), round(b * FPS) + 1) / FPS
    fig, axes = plt.subplots(2, 3, figsize=(15, 7.5), height_ratios=(1, 1.5),
                             layout="constrained")
    for col, name in enumerate(("classical", "country", "jazz")):
        piece = planned(demo_file(), preset=name)
        wrist = piece.plan.world_right(t)
        v = speed(wrist, FPS)
        top = render_plan(piece.plan, piece.rig, t).head_top
        top = (top - np.median(top, axis=0)) * 100.0
        path = float(np.linalg.norm(np.diff(wrist, axis=0), axis=1).sum())
        ax = axes[0][col]
        seg = np.stack([wrist[:-1, :2], wrist[1:, :2]], axis=1)
        line = LineCollection(list(seg), cmap="viridis", lw=2.2)
        line.set_array(v[:-1])
        line.set_clim(0.0, 1.0)
        ax.add_collection(line)
        _kt, kp, kb = keyframes_in(piece, a, b)
        ax.scatter(kp[~kb, 0], kp[~kb, 1], s=14, c="k", zorder=3, label="keyframe")
        ax.scatter(kp[kb, 0], kp[kb, 1], marker="v", s=50, c="red", zorder=4,
                   label="beat keyframe")
        ax.set(xlim=(-0.6, 0.25), ylim=(1.15, 1.55), xlabel="x (m, character's left +)",
               ylabel="y (m)")
        ax.set_aspect("equal")
        ax.set_title(f"{name}: right wrist from the front, coloured by speed\n"
                     f"{a:.0f}-{b:.0f} s of the demo, path {path:.2f} m", fontsize=10)
        if col == 0:
            ax.legend(loc="lower left", fontsize=8)
        ax = axes[1][col]
        for beat in beats_in(piece, a, b):
            ax.axvline(beat, color="red", lw=0.8, alpha=0.35)
        ax.plot(t, v, color="C0", lw=1.2, label="wrist speed")
        ax.set(ylim=(0, 1.4), xlabel="time (s); red: beats")
        if col == 0:
            ax.set_ylabel("wrist speed (m/s)")
        tw = ax.twinx()
        tw.plot(t, top[:, 2], color="C1", lw=1.2, label="nod: head top forward (cm)")
        tw.plot(t, top[:, 0], color="C2", lw=1.2, label="sway: head top sideways (cm)")
        tw.set_ylim(-6, 6)
        if col == 2:
            tw.set_ylabel("head top (cm)")
        if col == 0:
            tw.legend(loc="upper left", fontsize=8)
    fig.colorbar(line, ax=axes[0].tolist(), label="wrist speed (m/s)", shrink=0.9)
    fig.savefig(out, dpi=90)
    plt.close(fig)


def e1_e2(out: Path) -> None:
    """E1 against E2 on 8-16 s of the demo: the wrist against its keyframe polyline."""
    plt = pyplot()
    a, b = WINDOW
    t = np.arange(round(a * FPS), round(b * FPS) + 1) / FPS
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True, layout="constrained")
    for ax, name in zip(axes, ("e1", "e2"), strict=True):
        piece = planned(demo_file(), preset=name)
        wrist = piece.plan.world_right(t)
        path = float(np.linalg.norm(np.diff(wrist, axis=0), axis=1).sum())
        _kt, kp, kb = keyframes_in(piece, a, b)
        ax.plot(wrist[:, 0], wrist[:, 1], lw=1.6, label="right wrist")
        ax.plot(kp[:, 0], kp[:, 1], "k.--", lw=0.7, ms=5, label="keyframes")
        ax.scatter(kp[kb, 0], kp[kb, 1], marker="v", s=50, c="red", zorder=4, label="beats")
        ax.set(xlim=(-0.6, 0.25), ylim=(1.15, 1.55), xlabel="x (m, character's left +)")
        ax.set_aspect("equal")
        ax.set_title(f"{name} (L1 {piece.plan.plans[0].params.l1:g}): "
                     f"path {path:.2f} m in {b - a:.0f} s")
    axes[0].set_ylabel("y (m)")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.savefig(out, dpi=90)
    plt.close(fig)


def band_rests(out: Path) -> None:
    """The band file's right hand and head speeds over the whole piece, its
    melody channel alone against the default, shaded where another part leads."""
    from live.render.offline import frame_times, render_plan
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(12, 5.5), sharex=True, sharey=True,
                             layout="constrained")
    runs = (({"follow_gap_s": 0.0}, "melody channel only (midi.follow_gap_s 0)"),
            ({}, "default: another part leads while the melody rests"))
    colours = plt.get_cmap("tab10")
    smooth = np.ones(int(0.25 * FPS)) / int(0.25 * FPS)
    for ax, (midi, label) in zip(axes, runs, strict=True):
        piece = planned(BAND, midi=midi)
        t = frame_times(piece.song.duration_s, FPS)
        rendered = render_plan(piece.plan, piece.rig, t)
        wrist = rendered.positions[:, piece.rig.index("r_wrist")]
        slow = 100.0 * float(np.mean(np.convolve(speed(wrist, FPS), smooth, mode="same") < 0.01))
        for lead in piece.song.followed:
            ax.axvspan(lead.start_s, lead.end_s, color=colours(lead.channel % 10), alpha=0.15)
            ax.text((lead.start_s + lead.end_s) / 2, 0.85, f"ch {lead.channel}", fontsize=7,
                    ha="center", va="top", transform=ax.get_xaxis_transform(),
                    rotation=90 if lead.end_s - lead.start_s < 8 else 0)
        for points, name, colour, width in ((wrist, "right wrist", "C0", 0.7),
                                            (rendered.head_top, "head top", "k", 0.7)):
            v = np.convolve(speed(points, FPS), smooth, mode="same")
            ax.plot(t, v, color=colour, lw=width, alpha=0.85, label=name)
        ax.set(ylim=(0, 0.9), ylabel="speed (m/s)")
        ax.set_title(f"{label}: right hand under 1 cm/s (still or breathing) {slow:.0f}% of "
                     "frames", fontsize=10)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("time (s); shaded: the part that leads while the melody rests")
    fig.suptitle(f"The band file ({BAND.name}, {piece.song.duration_s:.0f} s, melody "
                 f"channel {piece.song.melody_channel}): speeds smoothed over 0.25 s")
    fig.savefig(out, dpi=90)
    plt.close(fig)


def dynamics_piece(velocity: int, tmp: Path) -> Piece:
    from live.midi.edits import revoiced
    name = "demo_pp.mid" if velocity < 64 else "demo_ff.mid"
    return planned(revoiced(demo_file(), tmp / name, velocity, velocity))


def dynamics_plot(out: Path, velocity: int) -> None:
    from live.render.plot import plot_trajectories
    with tempfile.TemporaryDirectory() as tmp:
        piece = dynamics_piece(velocity, Path(tmp))
        title = (f"{Path(piece.song.path).name}: right hand, first segments "
                 f"(rig {piece.rig.name}, every velocity {velocity})")
        plot_trajectories(piece.plan, piece.song.notes, out, title)


def dynamics_frames(out: Path) -> None:
    """The demo at pp and ff at three moments, from the front and the side."""
    moments = (6.0, 21.5, 40.0)
    with tempfile.TemporaryDirectory() as tmp:
        pp, ff = dynamics_piece(35, Path(tmp)), dynamics_piece(112, Path(tmp))
    shots = [(piece, t, side) for side in (False, True) for t in moments for piece in (pp, ff)]
    titles = [f"{'pp' if piece is pp else 'ff'} {t:g} s, {'side' if side else 'front'}"
              for piece, t, side in shots]
    frame_grid(out, frames(shots), titles, cols=6,
               suptitle="the demo at velocity 35 (pp) and 112 (ff): pp left, ff right of each pair",
               dpi=80)


def long_silence(out: Path) -> None:
    """12 s of silence in every part cut into the demo at its first bar line
    after 30 s: the last sweep, the low rest, the preparation rising, the entry."""
    from live.midi.edits import silenced
    from live.motion.reach import body_frame
    with tempfile.TemporaryDirectory() as tmp:
        gap_s = 12.0
        cut = silenced(demo_file(), Path(tmp) / "demo_silence.mid", 30.0, gap_s)
        piece = planned(Path(tmp) / "demo_silence.mid")
    entry = cut + gap_s
    t = np.arange(round((entry - 2.0) * FPS), round(entry * FPS) + 1) / FPS
    low = body_frame(piece.rig, piece.plan.plans[0].params).low_right
    right = piece.plan.world_right(t)
    away = np.linalg.norm(right - low, axis=1) > 0.05
    rise = float(t[np.argmax(away)])
    rising = round((rise + entry) / 2 * FPS) / FPS
    moments = ((cut - 0.2, "just before the silence"),
               (cut + 6.0, f"settled, {6.0:g} s in"),
               (rising, f"rising, {entry - rising:.2f} s before the entry"),
               (entry, "the entry"))
    shots = [(piece, m, side) for side in (False, True) for m, _ in moments]
    titles = [f"{label} ({'side' if side else 'front'})"
              for side in (False, True) for _, label in moments]
    frame_grid(out, frames(shots), titles, cols=4,
               suptitle=f"the demo with {gap_s:g} s of silence at {cut:.1f} s: the arm leaves "
                        f"the low rest {entry - rise:.2f} s before the entry")


def hands(out: Path) -> None:
    """The right hand conducting in classical (an open palm) and country
    (gathered on a baton) and the left hand open in a loud passage: rendered
    frames of the demo, from the front and from the hand's side."""
    t = 21.5                               # a broad, loud passage of the demo
    shots = [("classical", "r", "right, classical"), ("country", "r", "right, country"),
             (None, "l", "left, default")]
    states, titles = [], []
    for side in (False, True):
        for preset, hand, title in shots:
            state = bare(view_state(planned(demo_file(), preset=preset), t))
            wrist, tip = joint_at(state, f"{hand}_wrist"), joint_at(state, f"{hand}_middle3")
            # the second row from the hand's outside and below: the palm and the curl
            yaw = (-1.0 if hand == "r" else 1.0) * math.pi / 3 if side else 0.0
            states.append((state, close_up(0.5 * (wrist + tip), 0.36, yaw, -20.0 if side else 8.0)))
            titles.append(f"{title}, {'outside' if side else 'front'}")
    frame_grid(out, drawn(states), titles, cols=3,
               suptitle=f"the hands at {t:g} s of the demo: hand_grip 0.15 (classical) and 0.9 "
                        f"(country)")


def face_blink(out: Path) -> None:
    """The bundled avatar's face through one blink of the demo (its VRM has
    no Blink expression: the view draws its eyes), from the front and three
    quarters."""
    from live.motion.face import CLOSE_S, SHUT_S, blink_starts, track_of
    piece = planned(demo_file(), rig=str(ROOT / "live" / "data" / "avatar.vrm"))
    track = track_of(piece.segments, piece.plan.plans, piece.plan.plans[0].params.variation_seed)
    start = blink_starts(track, 10.0, 40.0)[0]
    moments = ((start - 0.3, "open"), (start + CLOSE_S * 0.6, "closing"),
               (start + CLOSE_S + SHUT_S / 2, "shut"), (start + CLOSE_S + SHUT_S + 0.035, "opening"))
    states, titles = [], []
    for side in (False, True):
        for t, label in moments:
            state = bare(view_state(piece, round(t * FPS) / FPS))
            head = joint_at(state, "skullbase")
            states.append((state, close_up(head + np.array([0.0, 0.09, 0.0]), 0.55,
                                           math.radians(-40.0) if side else 0.0)))
            blink = state.face.blink if state.face is not None else 0.0
            titles.append(f"{label}, blink {blink:.2f} ({'three quarters' if side else 'front'})")
    frame_grid(out, drawn(states, (360, 360)), titles, cols=4,
               suptitle=f"a blink of the demo at {start:.2f} s on the bundled avatar")


def legs(out: Path) -> None:
    """The weight moving from one leg to the other at a phrase boundary of the
    demo (country: a shift every 12 s or more, a knee dip on beats), the whole
    body from the side and the front."""
    from live.render.offline import render_plan
    piece = planned(demo_file(), preset="country")
    t = np.arange(0.0, piece.song.duration_s, 1.0 / FPS)
    hips = render_plan(piece.plan, piece.rig, t).positions[:, piece.rig.index("sacroiliac"), 0]
    moving = np.abs(np.gradient(hips, 1.0 / FPS))
    mid = float(t[int(np.argmax(moving))])             # the steepest of the shifts
    moments = ((mid - 2.0, "before"), (mid, "shifting"), (mid + 2.0, "after"))
    still = np.array([hips.mean(), 0.62, 0.0])          # the camera stays put: the hips move in it
    states, titles = [], []
    for side in (True, False):
        for m, label in moments:
            state = bare(view_state(piece, round(m * FPS) / FPS))
            x = 100.0 * (joint_at(state, "sacroiliac")[0] - hips.mean())
            states.append((state, close_up(still, 2.6, -math.pi / 2 if side else 0.0, 4.0)))
            titles.append(f"{label}, {m:.1f} s: hips {x:+.1f} cm, {'side' if side else 'front'}")
    frame_grid(out, drawn(states), titles, cols=3,
               suptitle=f"the weight moving between the legs at {mid:.1f} s of the demo (country)")


FIGURES: dict[str, Callable[[Path], None]] = {
    "styles": styles,
    "e1-e2": e1_e2,
    "band-rests": band_rests,
    "dynamics-pp": lambda out: dynamics_plot(out, 35),
    "dynamics-ff": lambda out: dynamics_plot(out, 112),
    "dynamics-frames": dynamics_frames,
    "long-silence": long_silence,
    "hands": hands,
    "face-blink": face_blink,
    "legs": legs,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"pictures to make (default: all): {', '.join(FIGURES)}")
    parser.add_argument("--out", type=Path, default=DOCS, help="folder to write NAME.png into")
    parser.add_argument("--list", action="store_true", help="list the pictures and stop")
    args = parser.parse_args(argv)
    if args.list:
        print("\n".join(FIGURES))
        return 0
    unknown = [n for n in args.names if n not in FIGURES]
    if unknown:
        parser.error(f"no recipe for {', '.join(unknown)}: choose from {', '.join(FIGURES)}")
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.names or FIGURES:
        out = args.out / f"{name}.png"
        FIGURES[name](out)
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
