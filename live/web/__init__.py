"""The avatar in a browser: a page the daemon serves, drawn by three-vrm.

``live-motion run --web [HOST:]PORT`` serves ``live/web/static`` (the page,
three.js and @pixiv/three-vrm vendored) and each performer's avatar over
HTTP, and the frames over a WebSocket on the same port:

    live.web.protocol   the messages (pure): the show's hello, a frame's bytes
    live.web.files      the table of what may be served (nothing else is)
    live.web.server     WebServer (one asyncio thread), WebSink (a performer's Sink)

The server needs ``websockets``, the ``[web]`` extra; :func:`require` says so
in one line when it is missing.
"""
from __future__ import annotations

import importlib.util
from typing import TYPE_CHECKING

from live import lazy_exports
from live.errors import LiveMotionError

if TYPE_CHECKING:   # handed out when first asked for (the server imports websockets)
    from live.web.files import avatar_of, avatar_url
    from live.web.protocol import FrameEncoder, shown
    from live.web.server import WebServer, WebSink

EXTRA_HINT = "--web needs the websockets package: pip install 'live-motion[web]'"


class WebUnavailable(LiveMotionError):
    """The [web] extra is not installed."""


def require() -> None:
    """Raise WebUnavailable (one line) unless the server can run here."""
    if importlib.util.find_spec("websockets") is None:
        raise WebUnavailable(EXTRA_HINT)


__all__ = ["EXTRA_HINT", "FrameEncoder", "WebServer", "WebSink", "WebUnavailable", "avatar_of",
           "avatar_url", "require", "shown"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
