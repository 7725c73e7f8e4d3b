"""The view in a real X window (Xvfb, GLX on llvmpipe) beside a pipeline
thread that publishes snapshots at 60 Hz on the project's frame clock: the
publisher keeps its rate while the window draws, and key and mouse events
change the camera and the parameter selection.

The window runs in a child process (pyglet fixes its platform per process,
and the other view tests run headless); the child prints its measurements
as one JSON line.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.realtime

ROOT = Path(__file__).resolve().parent.parent
RUN_S = 3.0
LATE_SHARE = 0.15     # frames late by half a period or more, on a loaded machine
SKIPPED_SHARE = 0.02  # frames a stall made the clock skip: the share the rate allows
FPS = 60.0


class Xvfb:
    """A private X server on a display number it picks itself (-displayfd)."""

    def __init__(self) -> None:
        if shutil.which("Xvfb") is None:   # tests/setup.sh installs it: never skip
            pytest.fail("Xvfb is not installed (apt-get install xvfb xauth)")
        read, write = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write)
        with os.fdopen(read) as pipe:
            number = pipe.readline().strip()
        if not number:
            self.stop()
            pytest.fail("Xvfb did not report a display number")
        self.display = f":{number}"

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture()
def xvfb():
    server = Xvfb()
    try:
        yield server
    finally:
        server.stop()


def _child() -> None:
    """Runs under Xvfb: a publisher thread, the window, scripted events."""
    import threading
    import time
    from collections import deque

    import numpy as np
    import pyglet

    from live.body.rig import forward_kinematics
    from live.body.rigs import load_rig
    from live.runtime.frame_clock import FrameClock, favour_the_frame_thread, frame_work
    from live.view import Param, ViewState, open_view
    from live.view.demo import swing_poses

    rig = load_rig("adult")
    wrist = rig.index("r_wrist")
    params = (Param("w1", 1.0, 0.0, 100.0, 0.1), Param("motion.l1", 0.25, 0.0, 1.0, 0.02))
    latest = [ViewState()]
    stop = threading.Event()
    favour_the_frame_thread()    # as the daemon does: the window and the frames share the interpreter
    # as the daemon does too: the kernels loaded before the clock starts (a
    # first call loads a kernel's machine code, a stall of a few frames)
    forward_kinematics(rig, swing_poses(rig, np.zeros(31)))
    clock = FrameClock(FPS)
    published: list[float] = []

    def publish() -> None:
        t0 = clock.start()
        trail: deque = deque(maxlen=90)
        k = 0
        while (deadline := clock.wait(stop.is_set)) is not None:
            t = deadline - t0
            with frame_work():
                ahead = swing_poses(rig, t + np.linspace(0.0, 1.0, 31))
                pos = forward_kinematics(rig, ahead).positions[:, wrist]
            trail.append(pos[0])
            latest[0] = ViewState(rig=rig, pose=ahead.frame(0), time_s=t, trail=np.array(trail),
                                  path=pos, boundaries=pos[[15]], last_beat_s=t - (t % 0.625),
                                  tempo_bpm=96.0, segment=int(t / 2.5), params=params, seq=k)
            published.append(time.perf_counter())
            k += 1

    sent: list = []
    view = open_view(lambda: latest[0], lambda n, v: sent.append([n, v]), sent.append,
                     width=640, height=480, vsync=False, fps=FPS,
                     screenshot_dir=os.environ["SHOT_DIR"])
    worker = threading.Thread(target=publish, name="publisher")
    worker.start()
    out: dict = {"renderer": pyglet.gl.gl_info.get_renderer(), "platform": type(view.window).__name__,
                 "raster_threads": os.environ.get("LP_NUM_THREADS")}

    def script(dt: float) -> None:
        from pyglet.window import key, mouse
        win, cam = view.window, view.camera
        yaw, pitch, dist = cam.yaw, cam.pitch, cam.distance
        win.dispatch_event("on_mouse_drag", 320, 240, 60, 20, mouse.LEFT, 0)
        win.dispatch_event("on_mouse_scroll", 320, 240, 0, 3)
        out["orbited"] = view.camera.yaw != yaw and view.camera.pitch != pitch
        out["zoomed"] = view.camera.distance < dist
        win.dispatch_event("on_key_press", key.TAB, 0)
        out["selected"] = view.selection.index
        win.dispatch_event("on_text_motion", key.MOTION_RIGHT)
        win.dispatch_event("on_key_press", key.H, 0)
        out["hud_hidden"] = not view.show_hud
        win.dispatch_event("on_key_press", key.H, 0)
        win.dispatch_event("on_key_press", key.F, 0)
        out["fullscreen"] = [win.fullscreen, *win.get_size()]
        win.dispatch_event("on_key_press", key.F, 0)
        out["windowed"] = [win.fullscreen, *win.get_size()]
        win.dispatch_event("on_key_press", key.S, 0)    # saved after the next draw

    def shot(dt: float) -> None:
        from PIL import Image
        view._writer.join(5)
        img = np.asarray(Image.open(view.last_screenshot).convert("RGB"))
        out["screenshot"] = [*img.shape, float(img.std())]

    pyglet.clock.schedule_once(script, 1.0)
    pyglet.clock.schedule_once(shot, 1.5)
    pyglet.clock.schedule_once(lambda dt: view.request_close(), RUN_S)
    started = time.perf_counter()
    view.run()
    elapsed = time.perf_counter() - started
    stop.set()
    worker.join(5)
    gaps = np.diff(published)
    out.update(sent=sent, view_frames=view.frames, fresh=view.fresh, elapsed=elapsed,
               published=len(published),
               publish_rate=(len(published) - 1) / (published[-1] - published[0]),
               gap_p99_ms=float(np.percentile(gaps, 99) * 1e3),
               late=clock.stats.late, skipped=clock.stats.skipped,
               wake_p99_ms=clock.stats.recent()["p99_ms"])
    print(json.dumps(out))


@pytest.mark.display
def test_window_keeps_the_pipeline_rate_and_answers_events(xvfb, tmp_path):
    env = dict(os.environ, DISPLAY=xvfb.display, SHOT_DIR=str(tmp_path))
    env.pop("WAYLAND_DISPLAY", None)
    done = subprocess.run([sys.executable, "-c", "import tests.test_view_window as t; t._child()"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert r["platform"] == "XlibWindow"
    # software GL leaves a core to the frame thread (live/view/display.py)
    assert r["raster_threads"] == os.environ.get("LP_NUM_THREADS", str(max(1, os.cpu_count() - 1)))
    timing = {k: r[k] for k in ("published", "publish_rate", "late", "skipped", "gap_p99_ms",
                                "wake_p99_ms", "view_frames", "fresh", "renderer")}
    print(f"\n{timing}")
    # The pipeline thread holds 60 Hz while the window draws beside it: no frame
    # lost but a couple, and few late by more than half a period (the window is
    # drawn by software GL on the same 2 cores as the rest of the suite; with a
    # busy loop on one of them, 7 % were late and 3 of 180 skipped)
    assert r["publish_rate"] == pytest.approx(FPS, rel=0.03), timing
    assert r["skipped"] <= SKIPPED_SHARE * r["published"], timing
    assert r["late"] <= LATE_SHARE * r["published"], timing
    # the window drew steadily (at 24 fps or more), and most draws found a fresh snapshot
    assert r["view_frames"] >= 0.4 * FPS * RUN_S, timing
    assert r["fresh"] >= 0.5 * r["view_frames"], timing
    # the events reached the view
    assert r["orbited"] and r["zoomed"] and r["hud_hidden"], r
    assert r["selected"] == 1 and r["sent"] == [["motion.l1", 0.27]], r
    assert r["fullscreen"] == [True, 1024, 768] and r["windowed"] == [False, 640, 480], r
    h, w, _, spread = r["screenshot"]
    assert (h, w) == (480, 640) and spread > 10, r    # the window's size when S was pressed


@pytest.mark.display
def test_the_real_daemon_keeps_its_frame_rate_with_its_window_open(xvfb, tmp_path):
    """`live-motion run` on a display opens the window (pyglet on the main
    thread) and its VMC output still holds the frame rate."""
    import numpy as np

    from tests.support.oscwire import UdpRecorder, vmc_frames
    env = dict(os.environ, DISPLAY=xvfb.display)
    env.pop("WAYLAND_DISPLAY", None)
    stats = tmp_path / "stats.json"
    with UdpRecorder() as vmc:
        proc = subprocess.Popen(
            [sys.executable, "-m", "live", "run", "demo", "--lookahead", "1",
             "--vmc", f"127.0.0.1:{vmc.port}", "--no-control", "--stats-json", str(stats)],
            cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True)
        try:   # the daemon takes seconds to start on a loaded machine: 6 s from its first frame
            give_up = time.monotonic() + 60.0
            while not vmc.datagrams and time.monotonic() < give_up and proc.poll() is None:
                time.sleep(0.1)
            time.sleep(6.0)
        finally:
            proc.send_signal(signal.SIGINT)
            err = proc.communicate(timeout=10)[1]
    assert proc.returncode == 0, err
    assert "running headless" not in err          # the window opened
    frames = vmc_frames(vmc.datagrams)
    times = np.array([t for t, _ in frames])[int(FPS):-int(FPS) // 2]
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert rate == pytest.approx(FPS, rel=0.02)
    doc = json.loads(stats.read_text())
    # frames a stall made the clock skip: no larger a share than the rate allows
    assert doc["thread_failures"] == 0 and doc["skipped_frames"] <= 0.02 * doc["frames"]
