"""A frame of the demo song as the live view would show it, through the
real pipeline (song, segmentation, planner, IK): the README screenshot and
the tests' demo frame.

    python -m live.view.snapshot docs/view.png --time 21.5
    python -m live.view.snapshot docs/vrm-side.png --rig tests/data/vrm/cryptovoxels.vrm --side
"""
from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from live.body.rig import DEFAULT_RIG
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.config.sections import ViewSection
from live.view.camera import OrbitCamera
from live.view.params import gui_params
from live.view.state import ViewState

FPS = 60.0


def demo_state(time_s: float, config: Mapping[str, Any] | None = None, rig_name: str = DEFAULT_RIG,
               song_name: str = "demo") -> ViewState:
    """The ViewState at ``time_s`` of the song: pose, trail, the planned path
    through the next segment, its boundaries, the last beat, HUD and params."""
    from live.midi.song import load_song
    from live.motion.params import MotionParams
    from live.motion.planner import plan_song
    from live.render.offline import render_plan
    from live.segmentation.dp import segment_notes
    from live.segmentation.objective import SegmentParams
    from live.view.clip import clip_states

    config = config or load_config()
    rig = load_rig(rig_name)
    song = load_song(song_name, config=config)
    segments = segment_notes(song.notes, SegmentParams.from_config(config).for_notes(song.notes))
    plan = plan_song(segments, rig, MotionParams.from_config(config))
    starts = [song.notes[s.start].onset_s for s in segments]
    k = int(np.searchsorted(starts, time_s, side="right"))
    end = starts[k + 1] if k + 1 < len(starts) else song.duration_s
    trail_s = ViewSection.from_config(config).trail_s
    t0 = max(0.0, time_s - trail_s)
    times = np.arange(t0, max(end, time_s) + 0.5 / FPS, 1.0 / FPS)
    rendered = render_plan(plan, rig, times)
    states = clip_states(rig, rendered.pose, FPS, start_s=t0, boundaries_s=starts,
                         beats_s=[n.onset_s for n in song.notes if n.is_beat], trail_s=trail_s,
                         tempo_bpm=song.tempo_bpm, params=gui_params(config),
                         hud={"song": "demo: Bach, Air (BWV 1068)"})
    index = int(round((time_s - t0) * FPS))
    for i, state in enumerate(states):
        if i == index:
            return state
    raise ValueError(f"time {time_s} s is past the end of the song")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="PNG to write")
    parser.add_argument("--time", type=float, default=20.0, help="song time in seconds")
    parser.add_argument("--size", default="1280x720", help="WxH")
    parser.add_argument("--close-up", action="store_true", help="frame the upper body")
    parser.add_argument("--rig", default=DEFAULT_RIG, help="a rig name or file, a VRM avatar too")
    parser.add_argument("--side", action="store_true", help="from the avatar's right side")
    args = parser.parse_args(argv)
    from live.view.offscreen import Offscreen
    width, height = (int(v) for v in args.size.split("x"))
    state = demo_state(args.time, rig_name=args.rig)
    camera = OrbitCamera.framing(state.rig, args.close_up)
    if args.side:
        camera.yaw = -math.pi / 2      # yaw 0 is in front (+Z); the avatar's right is -X
    with Offscreen(width, height) as off:
        off.hud_info.fps = 60.0
        off.save_png(Path(args.out), state, camera)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
