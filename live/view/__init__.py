"""The avatar view (docs/VIEW.md): a 3D window, offscreen frames.

Public surface:

- ``ViewState``, ``Param`` (``state``): the snapshot a pipeline publishes.
- ``view_available(headless=False) -> (ok, reason)`` and ``ViewUnavailable``
  (``display``): whether a window (or headless EGL) can be opened, with a
  one-line reason instead of a pyglet traceback.
- ``open_view(get_state, control, preset, config=..., headless=...)
  -> AvatarView``; ``view.run()`` on the main thread, ``view.request_close()``
  from any thread.
- ``Offscreen`` (``offscreen``): frames as RGB arrays or PNGs, no screen.
- ``OrbitCamera`` (``camera``): the camera and its matrices, in numpy.

Importing this package does not import ``pyglet.window``: pyglet fixes its
platform (X11 or headless EGL) at that import, so it waits until a caller
says which one it wants.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from live.view.camera import OrbitCamera
from live.view.display import ViewUnavailable, prepare, require, view_available
from live.view.state import EMPTY_STATE, Param, ViewState

if TYPE_CHECKING:
    from live.view.window import AvatarView


def open_view(get_state: Callable[[], ViewState],
              control: Callable[[str, float], None] | None = None,
              preset: Callable[[str], None] | None = None, *,
              config: Mapping[str, Any] | None = None, headless: bool = False,
              **overrides: Any) -> AvatarView:
    """Open the avatar window (``headless=True``: an invisible EGL one).

    Settings come from the ``view:`` config section; keyword ``overrides``
    (``width``, ``height``, ``fullscreen``, ``screen``, ``fps``, ``vsync``,
    ``samples``, ``screenshot_dir``, ``caption``) win over it. Raises
    ``ViewUnavailable`` (one line) when there is no display."""
    prepare(headless)
    require(headless)
    from live.view.window import AvatarView, settings
    kwargs = settings(config)
    kwargs.update(overrides)
    return AvatarView(get_state, control, preset, **kwargs)


def __getattr__(name: str) -> Any:
    if name == "AvatarView":   # lazily: it imports pyglet.window
        from live.view.window import AvatarView
        return AvatarView
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["EMPTY_STATE", "AvatarView", "OrbitCamera", "Param", "ViewState", "ViewUnavailable",
           "open_view", "view_available"]
