"""What an open input and an open output share: their names, closing, and a
dead JACK server's port let go of rather than closed."""
from __future__ import annotations

import contextlib
import ctypes
import logging
from typing import Any

from live.midi.jack_probe import jack_port_orphaned, jack_server_token
from live.midi.native import NATIVE_ERRORS, quiet_native_stderr

log = logging.getLogger(__name__)


class OpenPort:
    """What an input and an output share: names, lifecycle, a dead server."""

    def __init__(self, port: Any, api: str, virtual: bool, full_name: str | None,
                 own: str | None) -> None:
        self._port = port
        self.api = api
        self.virtual = virtual
        self._full_name = full_name
        self.own = own or (full_name if virtual else None)   # the JACK port this client registered
        self._server = jack_server_token() if api == "jack" else None   # the server it lives on
        self._abandoned = False

    @property
    def name(self) -> str:
        """The name others see (``live-motion:in`` for a virtual port)."""
        return self._full_name or str(self._port.name)

    @property
    def closed(self) -> bool:
        return self._abandoned or bool(self._port.closed)

    @property
    def orphaned(self) -> bool:
        """Its JACK server died (down, or restarted without this client)."""
        return jack_port_orphaned(self.api, self.own, self._server)

    def _before_close(self) -> None:
        """What must happen before a live port closes (an output's last sends)."""

    def close(self) -> None:
        if self.closed:
            return
        if self.orphaned:
            self._abandoned = abandon_port(self._port)
            return
        self._before_close()
        with contextlib.suppress(*NATIVE_ERRORS), quiet_native_stderr():
            self._port.close()

    def __enter__(self):  # noqa: ANN204 - returns the subclass
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        kind = "virtual " if self.virtual else ""
        return f"<{type(self).__name__} {kind}{self.name!r} ({self.api})>"


def abandon_port(port: Any) -> bool:
    """Keep the port of a dead JACK server, unclosed, for the life of the process.

    Closing it holds the GIL for a whole second (RtMidi's output waits for a
    process callback that never comes: the daemon's frames stopped for 1 s),
    and once this process has a client of the restarted server it crashes
    libjack (SIGSEGV at the daemon's exit after a JACK restart with MIDI thru;
    tests/test_faults.py). Freeing it would close it (mido closes in
    ``__del__``), so its reference count is raised for good; the OS reclaims it
    at exit."""
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(port))
    log.info("let go of %s, a port of a JACK server that died", getattr(port, "name", port))
    return True
