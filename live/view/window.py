"""The live window: pyglet's main thread draws the latest snapshot.

``AvatarView`` reads ``get_state()`` once per draw and never waits: if the
pipeline published nothing new, the last snapshot is drawn again; if it
published several, only the newest is seen. Changes go out through
``control(name, value)`` and ``preset(name)``, which the daemon must make
non-blocking (validate and enqueue). Import this module only after
``display.prepare`` (``open_view`` does that).
"""
from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pyglet
from pyglet import gl
from pyglet.window import key, mouse

from live.errors import LiveMotionError
from live.view.camera import OrbitCamera
from live.view.controls import Selection
from live.view.display import ViewUnavailable
from live.view.hud import Hud, HudInfo
from live.view.keys import KEY_ACTIONS, MOTION_ACTIONS, PRESET_KEYS
from live.view.offscreen import read_pixels, save_png
from live.view.scene import Scene
from live.view.state import EMPTY_STATE, ViewState
from live.view.theme import Theme

log = logging.getLogger(__name__)
FPS_SMOOTHING = 0.05       # weight of the newest frame in the fps average


SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software rasterizer")


def is_software_renderer() -> bool:
    """True when the current context renders on the CPU (Mesa llvmpipe & co)."""
    renderer = gl.gl_info.get_renderer().lower()
    return any(name in renderer for name in SOFTWARE_RENDERERS)


def _gl_configs(samples: int) -> list[gl.Config | None]:
    """Configs to try, best first: multisampled, then plain, then anything."""
    # pyglet's stubs see its abstract base Config; at run time gl.Config is the
    # platform's concrete class (XlibConfig, HeadlessConfig ...)
    out: list[gl.Config | None] = []
    if samples > 1:
        out.append(gl.Config(double_buffer=True, depth_size=24, sample_buffers=1,  # type: ignore[abstract]  # concrete at run time
                             samples=samples))
    out.append(gl.Config(double_buffer=True, depth_size=24))  # type: ignore[abstract]  # concrete at run time
    out.append(None)
    return out


class AvatarView:
    """A window showing the avatar, driven by snapshots from another thread."""

    def __init__(self, get_state: Callable[[], ViewState],
                 control: Callable[[str, float], None] | None = None,
                 preset: Callable[[str], None] | None = None, *,
                 width: int = 1280, height: int = 720, fullscreen: bool = False,
                 screen: int = 0, fps: float = 60.0, vsync: bool = True, samples: int = 4,
                 show_hud: bool = True, theme: Theme | None = None,
                 screenshot_dir: str | Path = ".",
                 caption: str = "live-motion") -> None:
        self.get_state = get_state
        self.control = control or (lambda name, value: None)
        self.preset = preset or (lambda name: None)
        self.fps = fps
        self.theme = theme or Theme()
        self.screenshot_dir = Path(screenshot_dir)
        self.screen = self._screen(screen)
        self.window = self._window(width, height, fullscreen, vsync, samples, caption)
        if samples > 1 and is_software_renderer():
            # Multisampling triples llvmpipe's draw time (see `live-motion bench
            # view`); a software renderer gets a plain framebuffer instead.
            log.info("software renderer %s: drawing without multisampling",
                     gl.gl_info.get_renderer())
            self.window.close()
            self.window = self._window(width, height, fullscreen, vsync, 0, caption)
        self.keys = key.KeyStateHandler()
        self.window.push_handlers(self.keys)
        self.window.push_handlers(self)
        self.scene = Scene(self.theme)
        self.hud = Hud(self.theme, *self.window.get_size())
        self.info = HudInfo()
        self.selection = Selection()
        self.camera = OrbitCamera()
        self.show_hud = show_hud
        self.upper_body = False
        self.state: ViewState = EMPTY_STATE
        self.frames = 0             # draws
        self.fresh = 0              # draws that found a new snapshot
        self.draw_s = 0.0           # time of the latest draw (CPU side)
        self._framed = False
        self._last_draw: float | None = None
        self._shot = False
        self._close = threading.Event()
        self._closed = False
        self.last_screenshot: Path | None = None
        self._writer: threading.Thread | None = None

    # --- construction -------------------------------------------------------

    @staticmethod
    def _screen(index: int) -> Any:
        screens = pyglet.display.get_display().get_screens()
        if not 0 <= index < len(screens):
            raise ViewUnavailable(f"no screen {index}: this display has {len(screens)} "
                                  f"(0-{len(screens) - 1})")
        return screens[index]

    def _window(self, width: int, height: int, fullscreen: bool, vsync: bool, samples: int,
                caption: str) -> pyglet.window.Window:
        last: Exception | None = None
        # Fullscreen takes the screen at its own resolution: given a size,
        # pyglet would switch the projector's video mode instead.
        size = {} if fullscreen else {"width": width, "height": height}
        for config in _gl_configs(samples):
            try:
                return pyglet.window.Window(
                    caption=caption, resizable=True, vsync=vsync, fullscreen=fullscreen,
                    screen=self.screen, config=config, **size)
            except pyglet.window.NoSuchConfigException as err:
                last = err
            except Exception as err:  # a display that vanished, a GL error: one line
                raise ViewUnavailable(f"cannot open the view window: {err}") from None
        raise ViewUnavailable(f"no usable OpenGL 3.3 config: {last}")

    # --- running ------------------------------------------------------------

    def run(self) -> None:
        """Draw until the window closes (Esc, the close button, ``request_close``).
        Call on the main thread; the pipeline keeps running in its own threads."""
        pyglet.clock.schedule_interval(self._tick, 0.05)
        try:
            pyglet.app.run(1.0 / self.fps)
        finally:
            pyglet.clock.unschedule(self._tick)
            # pyglet 2.1 leaves its redraw scheduled and the window event queue
            # off after run() returns; undo both so later windows (a second
            # view, an offscreen context) start cleanly.
            pyglet.clock.unschedule(pyglet.app.event_loop._redraw_windows)  # noqa: SLF001
            pyglet.window.Window._enable_event_queue = True  # noqa: SLF001

    def request_close(self) -> None:
        """Ask the view to close; safe from any thread. Besides the flag the
        tick polls, an ``on_close`` is posted to the platform loop (pyglet's
        thread-safe way in): it wakes a loop that is idle in select()."""
        self._close.set()
        try:
            pyglet.app.platform_event_loop.post_event(self.window, "on_close")
        except Exception:  # noqa: BLE001 - the flag alone still closes it
            log.debug("post_event failed", exc_info=True)

    def _tick(self, dt: float) -> None:
        if self._close.is_set():
            self.close()

    def close(self) -> None:
        """Close the window and end ``run`` (main thread only)."""
        if not self._closed:
            self._closed = True
            self.window.close()
        # pyglet's loop ends by itself only when every window is gone; an
        # offscreen context of the same process must not keep the view running.
        pyglet.app.exit()

    def on_close(self) -> bool:
        self.close()
        return True

    # --- drawing ------------------------------------------------------------

    def _snapshot(self) -> ViewState:
        try:
            state = self.get_state()
        except Exception:  # the publisher's bug must not take the stage screen down
            log.exception("get_state failed; drawing the previous snapshot")
            return self.state
        return state if isinstance(state, ViewState) else self.state

    def on_draw(self) -> None:
        t0 = time.perf_counter()
        state = self._snapshot()
        if state is not self.state:
            self.fresh += 1
        self.state = state
        if not self._framed and state.rig is not None:
            self.camera = OrbitCamera.framing(state.rig)
            self._framed = True
        fbw, fbh = self.window.get_framebuffer_size()
        self.scene.draw(state, self.camera, fbw, fbh)
        if self.show_hud:
            self.info.fps = self._fps(t0)
            self.info.sent = self.selection.unconfirmed(state.params, t0)
            self.hud.update(state, self.info)
            self.hud.draw()
        if self._shot:
            self._shot = False
            self._save_screenshot(read_pixels(fbw, fbh))
        self.frames += 1
        self.draw_s = time.perf_counter() - t0

    def _fps(self, now: float) -> float:
        if self._last_draw is not None and now > self._last_draw:
            inst = 1.0 / (now - self._last_draw)
            self.info.fps = inst if self.info.fps == 0 else \
                (1 - FPS_SMOOTHING) * self.info.fps + FPS_SMOOTHING * inst
        self._last_draw = now
        return self.info.fps

    def on_resize(self, width: int, height: int) -> None:
        self.hud.resize(width, height)

    # --- input --------------------------------------------------------------

    def on_key_press(self, symbol: int, modifiers: int) -> bool:
        if symbol in PRESET_KEYS:
            self._preset(PRESET_KEYS[symbol])
            return True
        action = KEY_ACTIONS.get(symbol)
        if action == "next_param" and modifiers & key.MOD_SHIFT:
            action = "prev_param"
        if action is None:
            return False
        self.do(action)
        return True   # also keeps pyglet's default Esc handler from running twice

    def on_text_motion(self, motion: int) -> bool:
        action = MOTION_ACTIONS.get(motion)
        if action is None:
            return False
        self.do(action)
        return True

    def on_mouse_drag(self, x: int, y: int, dx: int, dy: int, buttons: int,
                      modifiers: int) -> None:
        if buttons & mouse.LEFT and not modifiers & key.MOD_SHIFT:
            self.camera.orbit(dx, dy)
        elif buttons & (mouse.RIGHT | mouse.MIDDLE | mouse.LEFT):
            self.camera.pan(dx, dy, self.window.get_size()[1])

    def on_mouse_scroll(self, x: int, y: int, scroll_x: float, scroll_y: float) -> None:
        self.camera.zoom(scroll_y)

    def do(self, action: str) -> None:
        """Perform a named action (the key table's values); public for scripting."""
        params = self.state.params
        if action in ("next_param", "prev_param"):
            self.selection.move(params, 1 if action == "next_param" else -1)
        elif action in ("increase", "decrease"):
            fine = bool(self.keys[key.LSHIFT] or self.keys[key.RSHIFT])
            change = self.selection.nudge(params, 1 if action == "increase" else -1, fine,
                                          time.perf_counter())
            if change is not None:
                self._send(lambda: self.control(*change))
        elif action == "fullscreen":
            self._toggle_fullscreen()
        elif action == "screenshot":
            self._shot = True
        elif action == "toggle_hud":
            self.show_hud = not self.show_hud
        elif action == "reset_camera":
            self.camera = OrbitCamera.framing(self.state.rig, self.upper_body)
        elif action == "toggle_framing":
            self.upper_body = not self.upper_body
            self.camera = OrbitCamera.framing(self.state.rig, self.upper_body)
        elif action == "quit":
            self.close()

    def _preset(self, index: int) -> None:
        presets = self.state.presets
        if index < len(presets):
            self._send(lambda: self.preset(presets[index]))
        else:
            self.info.note = f"no preset {index + 1} (have {len(presets)})"

    def _send(self, call: Callable[[], None]) -> None:
        try:
            call()
            self.info.note = ""
        except (LiveMotionError, ValueError, KeyError) as err:
            self.info.note = str(err).splitlines()[0] if str(err) else type(err).__name__

    def _toggle_fullscreen(self) -> None:
        try:
            self.window.set_fullscreen(not self.window.fullscreen, screen=self.screen)
        except Exception as err:  # headless windows and some WMs refuse
            self.info.note = f"fullscreen unavailable: {err}"

    def _save_screenshot(self, rgb: Any) -> None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = self.screenshot_dir / f"live-motion-{stamp}.png"
        n = 1
        while path.exists():
            n += 1
            path = self.screenshot_dir / f"live-motion-{stamp}-{n}.png"
        self.last_screenshot = path

        def write() -> None:
            try:
                save_png(path, rgb)
                self.info.note = f"saved {path}"
            except OSError as err:
                self.info.note = f"screenshot failed: {err.strerror or err}"
        # PNG encoding takes tens of ms: off the draw thread, so the view keeps its rate
        self._writer = threading.Thread(target=write, name="screenshot", daemon=True)
        self._writer.start()


def settings(config: Mapping[str, Any] | None) -> dict[str, Any]:
    """AvatarView keyword arguments from the ``view:`` config section."""
    view = (config or {}).get("view", {}) or {}
    names = ("width", "height", "fullscreen", "screen", "fps", "vsync", "samples",
             "show_hud", "screenshot_dir")
    out = {n: view[n] for n in names if n in view}
    out["theme"] = Theme.from_config(config)
    return out
