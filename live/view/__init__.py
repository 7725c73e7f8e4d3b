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

from live import lazy_exports
from live.view.camera import OrbitCamera
from live.view.display import ViewUnavailable, prepare, require, view_available
from live.view.state import EMPTY_STATE, Param, ViewState

if TYPE_CHECKING:   # handed out when first asked for (AvatarView imports pyglet.window)
    from live.view.avatar import avatar_model
    from live.view.clip import clip_states
    from live.view.demo import bar_times, beat_times, swing_poses
    from live.view.feed import ViewFeed
    from live.view.offscreen import Offscreen
    from live.view.params import gui_params
    from live.view.video import (
        VideoError,
        add_video_arguments,
        check_video,
        export_video,
        wants_video,
    )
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


__all__ = ["EMPTY_STATE", "AvatarView", "Offscreen", "OrbitCamera", "Param", "VideoError",
           "ViewFeed", "ViewState", "ViewUnavailable", "add_video_arguments", "avatar_model",
           "bar_times", "beat_times", "check_video", "clip_states", "export_video", "gui_params",
           "open_view", "prepare", "require", "swing_poses", "view_available", "wants_video"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
