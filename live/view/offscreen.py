"""Frames drawn without a screen: headless EGL into a framebuffer object,
read back as RGB numpy arrays (tests, the README screenshot, video export).

    with Offscreen(640, 360) as off:
        rgb = off.render(state)          # (360, 640, 3) uint8, top row first
        off.save_png("frame.png", state)

The scene is drawn into a multisampled RGBA8 + depth framebuffer (the EGL
surface's own format is often 16-bit) and resolved into a plain one that
``glReadPixels`` reads. One ``Offscreen`` is one GL context; make one and
render many frames with it.
"""
from __future__ import annotations

import ctypes
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from live.view.camera import OrbitCamera
from live.view.display import ViewUnavailable, prepare, require
from live.view.state import ViewState
from live.view.theme import Theme

if TYPE_CHECKING:  # pyglet is imported only once the GL platform is chosen (prepare)
    from pyglet.image.buffer import Renderbuffer


def read_pixels(width: int, height: int) -> np.ndarray:
    """The bound read framebuffer as (height, width, 3) uint8, top row first."""
    from pyglet import gl
    out = np.empty((height, width, 3), dtype=np.uint8)
    gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
    gl.glReadPixels(0, 0, width, height, gl.GL_RGB, gl.GL_UNSIGNED_BYTE,
                    out.ctypes.data_as(ctypes.POINTER(ctypes.c_ubyte)))
    return out[::-1]


def save_png(path: str | Path, rgb: np.ndarray, compress_level: int = 6) -> Path:
    from PIL import Image
    path = Path(path)
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(path, compress_level=compress_level)
    return path


class Offscreen:
    """A hidden GL context with a ``width`` x ``height`` framebuffer."""

    def __init__(self, width: int, height: int, *, theme: Theme | None = None,
                 config: Mapping[str, Any] | None = None, samples: int = 4,
                 hud: bool = True) -> None:
        if width < 16 or height < 16:
            raise ValueError(f"offscreen size must be at least 16x16, got {width}x{height}")
        # Headless EGL, unless this process already opened pyglet on a display,
        # in which case a hidden window there serves as well.
        require(headless=prepare(headless=True))
        import pyglet
        from pyglet import gl
        from pyglet.image.buffer import Framebuffer, Renderbuffer

        from live.view.hud import Hud, HudInfo
        from live.view.scene import Scene

        self.width, self.height = width, height
        self.theme = theme or Theme.from_config(config)
        try:
            self.window = pyglet.window.Window(width, height, visible=False,
                                               caption="live-motion offscreen")
        except Exception as err:  # any platform failure becomes one line
            raise ViewUnavailable(f"cannot create an offscreen GL context: {err}") from None
        self.window.switch_to()
        max_samples = gl.GLint()
        gl.glGetIntegerv(gl.GL_MAX_SAMPLES, ctypes.byref(max_samples))
        self.samples = max(0, min(samples, max_samples.value))
        self._buffers: list[Renderbuffer] = []
        self.draw_fbo = self._fbo(Framebuffer, Renderbuffer, gl, self.samples, depth=True)
        self.read_fbo = (self._fbo(Framebuffer, Renderbuffer, gl, 0, depth=False)
                         if self.samples > 1 else self.draw_fbo)
        self.scene = Scene(self.theme)
        self.show_hud = hud
        self.hud = Hud(self.theme, width, height) if hud else None
        self.hud_info = HudInfo()

    def _fbo(self, Framebuffer, Renderbuffer, gl, samples: int, depth: bool):  # noqa: N803
        fbo = Framebuffer()
        colour = Renderbuffer(self.width, self.height, gl.GL_RGBA8, samples)
        fbo.attach_renderbuffer(colour, attachment=gl.GL_COLOR_ATTACHMENT0)
        self._buffers.append(colour)
        if depth:
            z = Renderbuffer(self.width, self.height, gl.GL_DEPTH_COMPONENT24, samples)
            fbo.attach_renderbuffer(z, attachment=gl.GL_DEPTH_ATTACHMENT)
            self._buffers.append(z)
        fbo.bind()
        if not fbo.is_complete:
            raise ViewUnavailable(f"offscreen framebuffer incomplete: {fbo.get_status()}")
        fbo.unbind()
        return fbo

    def __enter__(self) -> Offscreen:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self.window is not None:
            self.window.close()
            self.window = None

    def draw(self, state: ViewState, camera: OrbitCamera | None = None) -> None:
        """Draw a frame into the framebuffer without reading it back (benchmarks)."""
        from pyglet import gl
        self.window.switch_to()
        camera = camera or OrbitCamera.framing(state.rig)
        self.draw_fbo.bind()
        self.scene.draw(state, camera, self.width, self.height)
        if self.hud is not None and self.show_hud:
            self.hud.update(state, self.hud_info)
            self.hud.draw()
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, 0)

    def read(self) -> np.ndarray:
        """The last drawn frame, resolved, as (height, width, 3) uint8."""
        from pyglet import gl
        if self.read_fbo is not self.draw_fbo:
            gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, self.draw_fbo.id)
            gl.glBindFramebuffer(gl.GL_DRAW_FRAMEBUFFER, self.read_fbo.id)
            gl.glBlitFramebuffer(0, 0, self.width, self.height, 0, 0, self.width, self.height,
                                 gl.GL_COLOR_BUFFER_BIT, gl.GL_NEAREST)
        gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, self.read_fbo.id)
        rgb = read_pixels(self.width, self.height)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, 0)
        return rgb

    def render(self, state: ViewState, camera: OrbitCamera | None = None) -> np.ndarray:
        self.draw(state, camera)
        return self.read()

    def save_png(self, path: str | Path, state: ViewState,
                 camera: OrbitCamera | None = None) -> Path:
        return save_png(path, self.render(state, camera))


def render_png(path: str | Path, state: ViewState, width: int = 1280, height: int = 720,
               camera: OrbitCamera | None = None, **kwargs: Any) -> Path:
    """One frame to a PNG (opens and closes a context: for one-offs)."""
    with Offscreen(width, height, **kwargs) as off:
        return off.save_png(path, state, camera)
