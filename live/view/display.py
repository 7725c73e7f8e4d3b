"""Is there somewhere to draw? One-line answers instead of pyglet tracebacks.

pyglet picks its platform (X11, or headless EGL) once, when ``pyglet.display``
or ``pyglet.window`` is first imported, and importing ``pyglet.window``
already opens a GL context. So this module decides the mode before any of
that happens and reports a failure as ``ViewUnavailable`` (a
``LiveMotionError``: the CLI prints it as one line, exit code 2).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

from live.errors import LiveMotionError


class ViewUnavailable(LiveMotionError, RuntimeError):
    """No window can be opened here; ``str(err)`` says why in one line."""


def _platform_locked() -> bool | None:
    """pyglet's mode if it is already fixed in this process (True: headless)."""
    if "pyglet.window" in sys.modules or "pyglet.display" in sys.modules:
        import pyglet
        return bool(pyglet.options["headless"])
    return None


def prepare(headless: bool) -> bool:
    """Fix pyglet's mode before first use; return the mode in force.

    A windowed process can still draw offscreen (into a hidden window), so
    asking for headless after pyglet started windowed is not an error here."""
    locked = _platform_locked()
    if locked is not None:
        return locked
    if not headless:
        # Mesa's software rasteriser (no GPU: a VM, a laptop's fallback) runs a
        # thread per core by default; the window leaves one core to the frame
        # and worker threads, or a draw would hold frames up.
        os.environ.setdefault("LP_NUM_THREADS", str(max(1, (os.cpu_count() or 1) - 1)))
    import pyglet
    pyglet.options["headless"] = headless
    # The shadow window is pyglet's spare context for loading resources
    # before a window exists; the view makes its window first, so skip it.
    pyglet.options["shadow_window"] = False
    return headless


def _no_display_reason() -> str | None:
    if not sys.platform.startswith(("linux", "freebsd", "openbsd")):
        return None
    if os.environ.get("DISPLAY"):
        return None
    if os.environ.get("WAYLAND_DISPLAY"):
        return ("no X display: WAYLAND_DISPLAY is set but DISPLAY is not, and pyglet "
                "needs XWayland (or run with --headless)")
    return "no display (DISPLAY is not set): run with --headless, or under xvfb-run"


def _x_refuses(name: str) -> str | None:
    """Why the X server ``name`` cannot be opened, or None if it can. Asked
    through libX11 directly, so a dead display does not fix pyglet's platform
    (the process can still draw offscreen with EGL afterwards)."""
    lib = ctypes.util.find_library("X11")
    if lib is None:
        return None     # let pyglet try, and say what it finds
    x11 = ctypes.cdll.LoadLibrary(lib)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = x11.XOpenDisplay(name.encode())
    if not handle:
        return f'Cannot connect to "{name}"'
    x11.XCloseDisplay(handle)
    return None


_cache: dict[bool, tuple[bool, str]] = {}


def view_available(headless: bool = False) -> tuple[bool, str]:
    """(True, what) if a window (``headless=False``) or an offscreen EGL
    context (``headless=True``) can be made; else (False, a one-line reason)."""
    if headless in _cache:
        return _cache[headless]
    answer = _probe(headless)
    if answer[0]:
        _cache[headless] = answer   # failures are re-checked: a display may come back
    return answer


def _probe(headless: bool) -> tuple[bool, str]:
    if not headless:
        if _platform_locked() is True:
            return False, "pyglet already runs headless in this process; cannot open a window"
        reason = _no_display_reason()
        if reason:
            return False, reason
        display = os.environ.get("DISPLAY", "")
        refused = _x_refuses(display) if display and _platform_locked() is None else None
        if refused:
            return False, (f"cannot open display {display}: {refused} "
                           f"(run with --headless, or under xvfb-run)")
    mode = prepare(headless)
    where = "headless EGL" if mode else f"display {os.environ.get('DISPLAY', '')}".strip()
    try:
        import pyglet.display
        pyglet.display.get_display()
        import pyglet.window  # noqa: F401  (fails here if there is no usable GL)
    except Exception as err:  # pyglet raises many types: NoSuchDisplayException, GLException, OSError, ImportError
        text = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        hint = ("install libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1" if headless
                else "run with --headless, or under xvfb-run")
        return False, f"cannot open {where}: {text} ({hint})"
    return True, where


def require(headless: bool = False) -> None:
    """Raise ViewUnavailable unless ``view_available(headless)``."""
    ok, reason = view_available(headless)
    if not ok:
        raise ViewUnavailable(reason)
