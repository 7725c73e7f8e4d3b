"""The avatar view drawn for real with headless EGL (Mesa llvmpipe): pixels
where the camera's own matrices put the joints, the trail, the path, the beat
flash, a demo frame, the window's controls; and one-line answers when there
is no display (in subprocesses, since pyglet fixes its platform per process).
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from live.body.rig import forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.view import OrbitCamera, Param, ViewState
from live.view.controls import Selection
from live.view.demo import raised_arm_pose
from live.view.theme import Theme

ROOT = Path(__file__).resolve().parent.parent
W, H = 480, 360
THEME = Theme()


def chroma(rgb) -> np.ndarray:
    c = np.asarray(rgb, dtype=float)
    return c / max(c.sum(), 1e-9)


def is_colour(pixel, base, tol: float = 0.035) -> bool:
    """Lighting scales a base colour by one factor, so a lit pixel keeps its
    chromaticity; it must also be bright enough for that to be meaningful."""
    px = np.asarray(pixel, dtype=float)
    return px.max() > 40 and np.abs(chroma(px) - chroma(base)).max() < tol


def is_background(pixel, tol: int = 4) -> bool:
    bg = np.round(np.asarray(THEME.background) * 255)
    return np.abs(np.asarray(pixel, dtype=float) - bg).max() <= tol


def at(img: np.ndarray, xy) -> np.ndarray:
    """The median colour of the 3x3 pixels around an (x, y-down) point."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = img[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3)
    return np.median(patch, axis=0)


@pytest.fixture(scope="module")
def rig():
    return load_rig("adult")


@pytest.fixture(scope="module")
def offscreen():
    from live.view.offscreen import Offscreen
    # No multisampling: edge pixels stay pure, so colour checks are exact.
    with Offscreen(W, H, samples=0, hud=False) as off:
        yield off


# --- no display: one line, no traceback ------------------------------------

def _probe(env_changes: dict[str, str | None], code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    for k, v in env_changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=60)


def test_no_display_gives_a_one_line_reason_not_a_traceback():
    code = ("import live.view as v\n"
            "ok, why = v.view_available()\n"
            "print(ok); print(why)\n"
            "try:\n"
            "    v.open_view(lambda: v.ViewState())\n"
            "except v.ViewUnavailable as err:\n"
            "    print('refused:', err)\n")
    done = _probe({"DISPLAY": None, "WAYLAND_DISPLAY": None}, code)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "False"
    assert "DISPLAY is not set" in lines[1] and "--headless" in lines[1]
    assert lines[2].startswith("refused: no display")
    assert "Traceback" not in done.stderr


@pytest.mark.display
def test_unreachable_display_is_one_line_and_offscreen_still_works():
    code = ("import live.view as v\n"
            "print(v.view_available())\n"
            "from live.view.offscreen import Offscreen\n"
            "with Offscreen(32, 32) as off:\n"
            "    print(off.render(v.ViewState()).shape)\n")
    done = _probe({"DISPLAY": ":4711", "WAYLAND_DISPLAY": None}, code)
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.strip().splitlines()
    assert first.startswith("(False, 'cannot open display :4711: Cannot connect")
    assert second == "(32, 32, 3)" and "Traceback" not in done.stderr


def test_wayland_without_xwayland_says_so():
    done = _probe({"DISPLAY": None, "WAYLAND_DISPLAY": "wayland-0"},
                  "import live.view as v; print(v.view_available()[1])")
    assert "XWayland" in done.stdout


# --- pixels -------------------------------------------------------------------

@pytest.mark.display
def test_rest_pose_limbs_where_the_camera_projects_the_joints(rig, offscreen):
    pose = rest_pose(rig)
    cam = OrbitCamera.framing(rig)
    img = offscreen.render(ViewState(rig=rig, pose=pose), cam)
    assert img.shape == (H, W, 3)
    pos = forward_kinematics(rig, pose).positions
    expect = {"r_elbow": THEME.right, "r_wrist": THEME.right, "l_elbow": THEME.left,
              "l_wrist": THEME.left, "vl5": THEME.body, "r_knee": THEME.legs}
    for joint, colour in expect.items():
        xy = cam.project(pos[rig.index(joint)], W, H)[0]
        assert 2 <= xy[0] < W - 2 and 2 <= xy[1] < H - 2, joint
        assert is_colour(at(img, xy), colour), (joint, at(img, xy), colour)
    head = pos[rig.index("skullbase")] + 0.55 * np.asarray(rig.end_sites[rig.index("skullbase")])
    assert is_colour(at(img, cam.project(head, W, H)[0]), THEME.head)
    # background: the top corners, and well above the head
    assert is_background(img[3, 3]) and is_background(img[3, W - 4])
    above = cam.project(pos[rig.index("skullbase")] + [0.0, 0.5, 0.0], W, H)[0]
    assert is_background(at(img, above))


@pytest.mark.display
def test_raised_right_arm_moves_its_colour(rig, offscreen):
    cam = OrbitCamera.framing(rig)
    rest = forward_kinematics(rig, rest_pose(rig)).positions
    pose = raised_arm_pose(rig, 80.0)
    raised = forward_kinematics(rig, pose).positions
    img = offscreen.render(ViewState(rig=rig, pose=pose), cam)
    wrist = rig.index("r_wrist")
    assert raised[wrist, 1] > rest[wrist, 1] + 0.4          # the wrist is up
    assert is_colour(at(img, cam.project(raised[wrist], W, H)[0]), THEME.right)
    assert not is_colour(at(img, cam.project(rest[wrist], W, H)[0]), THEME.right)
    # the left arm did not move
    assert is_colour(at(img, cam.project(raised[rig.index("l_wrist")], W, H)[0]), THEME.left)


@pytest.mark.display
def test_trail_path_and_boundaries_are_drawn_where_they_project(offscreen):
    cam = OrbitCamera()
    trail = np.c_[np.linspace(-0.6, 0.0, 30), np.full(30, 1.6), np.zeros(30)]
    path = np.c_[np.linspace(0.0, 0.6, 30), np.full(30, 0.9), np.zeros(30)]
    marker = np.array([[0.6, 1.3, 0.0]])
    img = offscreen.render(ViewState(trail=trail, path=path, boundaries=marker), cam)
    # the trail is opaque at its newest end, the path at its start
    assert is_colour(at(img, cam.project(trail[-3], W, H)[0]), THEME.trail, 0.05)
    assert is_colour(at(img, cam.project(path[2], W, H)[0]), THEME.path, 0.05)
    assert is_colour(at(img, cam.project(marker[0], W, H)[0]), THEME.boundary)
    assert is_background(at(img, cam.project([0.0, 1.25, 0.0], W, H)[0]))


@pytest.mark.display
def test_a_beat_flashes_the_floor(rig, offscreen):
    cam = OrbitCamera.framing(rig)
    feet = cam.project([0.25, 0.0, 0.15], W, H)[0]
    calm = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig), time_s=5.0), cam)
    flash = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig), time_s=5.0,
                                       last_beat_s=5.0), cam)
    later = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig), time_s=5.0,
                                       last_beat_s=4.0), cam)
    assert at(flash, feet).sum() > at(calm, feet).sum() + 30
    assert np.array_equal(at(later, feet), at(calm, feet))      # a second later it is gone


@pytest.mark.display
def test_demo_frame_screenshot_is_not_blank(tmp_path):
    from live.view.offscreen import Offscreen
    from live.view.snapshot import demo_state
    state = demo_state(20.0)
    assert state.rig is not None and len(state.trail) > 10 and len(state.path) > 10
    out = tmp_path / "demo.png"
    with Offscreen(640, 360) as off:
        off.save_png(out, state)
    from PIL import Image
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (360, 640, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 500          # shaded, not flat
    right = np.array([is_colour(p, THEME.right) for p in img[::4, ::4].reshape(-1, 3)])
    assert right.sum() > 20                                          # the conducting arm
    hud = img[5:40, 5:200]
    assert (hud.min(axis=-1) > 180).sum() > 30                       # HUD text drawn


# --- the window's controls (headless window, events dispatched directly) -----

@pytest.mark.display
def test_keys_and_mouse_drive_camera_selection_and_callbacks(rig, tmp_path):
    from live.view import open_view, prepare
    prepare(headless=True)      # before pyglet.window is imported: it fixes the platform
    from pyglet.event import EventDispatcher
    from pyglet.window import key, mouse
    params = (Param("w1", 1.0, 0.0, 100.0, 0.1), Param("motion.l1", 0.25, 0.0, 1.0, 0.02))
    state = ViewState(rig=rig, pose=rest_pose(rig), params=params, presets=("calm", "jazz"))
    sent, presets = [], []
    view = open_view(lambda: state, lambda n, v: sent.append((n, v)), presets.append,
                     headless=True, width=320, height=240, screenshot_dir=tmp_path)
    try:
        def send(*event):
            # A window queues events while no event loop runs; hand them over now.
            EventDispatcher.dispatch_event(view.window, *event)
        view.on_draw()
        yaw, dist = view.camera.yaw, view.camera.distance
        send("on_mouse_drag", 100, 100, 40, 0, mouse.LEFT, 0)
        assert view.camera.yaw != yaw
        send("on_mouse_scroll", 100, 100, 0, 2)
        assert view.camera.distance < dist
        send("on_key_press", key.TAB, 0)
        assert view.selection.index == 1
        send("on_text_motion", key.MOTION_RIGHT)
        send("on_text_motion", key.MOTION_RIGHT)   # builds on the unconfirmed value
        assert sent == [("motion.l1", 0.27), ("motion.l1", 0.29)]
        send("on_text_motion", key.MOTION_UP)
        send("on_text_motion", key.MOTION_LEFT)
        assert sent[-1] == ("w1", 0.9)
        send("on_key_press", key._2, 0)
        assert presets == ["jazz"]
        send("on_key_press", key._5, 0)
        assert "no preset 5" in view.info.note
        send("on_key_press", key.H, 0)
        assert not view.show_hud
        send("on_key_press", key.S, 0)
        view.on_draw()
        view._writer.join(5)
        assert view.last_screenshot.is_file()
        assert view.last_screenshot.name.startswith("live-motion-")
    finally:
        view.close()


@pytest.mark.display
def test_run_draws_until_asked_to_close_from_another_thread(rig):
    import threading

    from live.view import open_view
    state = ViewState(rig=rig, pose=rest_pose(rig))
    view = open_view(lambda: state, headless=True, width=320, height=240, fps=60)
    threading.Timer(0.6, view.request_close).start()
    view.run()
    assert view.frames >= 10 and view.fresh == 1     # one snapshot, drawn again and again


@pytest.mark.display
def test_a_failing_publisher_keeps_the_last_frame(rig):
    from live.view import open_view
    good = ViewState(rig=rig, pose=rest_pose(rig))
    calls = iter([good])

    def get_state():
        try:
            return next(calls)
        except StopIteration:
            raise RuntimeError("publisher bug") from None
    view = open_view(get_state, headless=True, width=320, height=240)
    try:
        view.on_draw()
        view.on_draw()
        assert view.state is good and view.frames == 2
    finally:
        view.close()


# --- pure parts ---------------------------------------------------------------

def test_selection_clamps_and_forgets_confirmed_values():
    p = (Param("x", 0.95, 0.0, 1.0, 0.1),)
    sel = Selection()
    assert sel.nudge(p, 1, False, now=0.0) == ("x", 1.0)
    assert sel.nudge(p, 1, False, now=0.1) == ("x", 1.0)         # clamped at hi
    assert sel.unconfirmed(p, now=0.2) == {"x": 1.0}
    confirmed = (Param("x", 1.0, 0.0, 1.0, 0.1),)
    assert sel.unconfirmed(confirmed, now=0.3) == {}
    assert sel.nudge(confirmed, -1, True, now=0.4) == ("x", 0.98)  # Shift: a fifth of a step


def test_state_checks_shapes_and_freezes_arrays():
    s = ViewState(trail=[[0, 1, 2], [3, 4, 5]])
    assert s.trail.dtype == np.float32 and not s.trail.flags.writeable
    with pytest.raises(ValueError, match=r"\(k, 3\)"):
        ViewState(path=[1, 2, 3])
    rig = load_rig("adult")
    with pytest.raises(ValueError, match="one frame"):
        ViewState(rig=rig, pose=rest_pose(rig, (2,)))


def test_projection_matches_the_camera_definition():
    cam = OrbitCamera(target=np.array([0.0, 1.0, 0.0]), yaw=0.0, pitch=0.0, distance=3.0)
    centre = cam.project(cam.target, 640, 480)[0]
    assert np.allclose(centre, [320, 240])
    # +X (the character's left) is on screen right seen from the front; +Y is up
    right = cam.project([0.5, 1.0, 0.0], 640, 480)[0]
    up = cam.project([0.0, 1.5, 0.0], 640, 480)[0]
    assert right[0] > 320 and up[1] < 240
    f = 240 / math.tan(cam.fovy / 2)
    assert right[0] - 320 == pytest.approx(0.5 / 3.0 * f)
