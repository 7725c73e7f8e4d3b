"""An output port: sends, counted failures, and its last sends drained on close."""
from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import mido

from live.errors import PortError
from live.midi.apis import list_ports, mido_backend
from live.midi.jack_probe import jack_port_names, own_port
from live.midi.native import NATIVE_ERRORS, one_line, quiet_native_stderr
from live.midi.open_port import OpenPort
from live.midi.port_names import CLIENT_NAME, match_port, new_port_name

log = logging.getLogger(__name__)

# How long a closing output waits after its last send: rtmidi's JACK output
# only queues a message for the next process cycle, and closing the port
# first loses it (the last all-notes-off and stop, at exit). A few periods.
OUTPUT_DRAIN_S = 0.1


class MidiOutput(OpenPort):
    """An open output port (``send``), a context manager."""

    def __init__(self, port: Any, api: str, virtual: bool, full_name: str | None = None,
                 own: str | None = None) -> None:
        super().__init__(port, api, virtual, full_name, own)
        self.send_failures = 0
        self._last_send = -float("inf")

    def send(self, message: mido.Message) -> bool:
        """Send one message; False (counted, logged once) if the port refused it."""
        try:
            self._port.send(message)
        except NATIVE_ERRORS as err:
            if self.send_failures == 0:
                log.warning("MIDI output %s: send failed: %s", self.name, one_line(err))
            self.send_failures += 1
            return False
        self._last_send = time.monotonic()
        return True

    def _before_close(self) -> None:
        if self.api == "jack":
            time.sleep(max(0.0, self._last_send + OUTPUT_DRAIN_S - time.monotonic()))

    def all_notes_off(self) -> None:
        """Sustain off and All Notes Off (CC 64 = 0, CC 123) on all 16 channels."""
        for channel in range(16):
            self.send(mido.Message("control_change", channel=channel, control=64, value=0))
            self.send(mido.Message("control_change", channel=channel, control=123, value=0))


def open_output(name: str, api: str = "auto", virtual: bool | None = None) -> MidiOutput:
    """Open an output port.

    ``virtual=False``: ``name`` must match an existing output port.
    ``virtual=True``: open a virtual output ``live-motion:NAME`` that others
    connect to. ``None`` (default): an existing port if ``name`` matches one,
    else a virtual one (``port.virtual`` says which).
    """
    chosen, backend = mido_backend(api)
    if virtual is not True:
        _, outputs = list_ports(chosen)
        try:
            target = match_port(name, outputs, "output port")
        except PortError:
            if virtual is False or any(name.casefold() in o.casefold() for o in outputs):
                raise  # unknown with virtual=False, or ambiguous: never guess
        else:
            before = jack_port_names() if chosen == "jack" else None
            port = _open(backend.open_output, chosen, target, "output")
            return MidiOutput(port, chosen, False, own=own_port(before))
    before = set(list_ports(chosen)[0])
    port = _open(backend.open_output, chosen, name, "output", virtual=True, client_name=CLIENT_NAME)
    return MidiOutput(port, chosen, True, new_port_name(before, list_ports(chosen)[0], name))


def _open(opener: Callable[..., Any], api: str, name: str, kind: str, **kwargs: Any) -> Any:
    try:
        with quiet_native_stderr():
            return opener(name, **kwargs)
    except NATIVE_ERRORS as err:
        what = "virtual " if kwargs.get("virtual") else ""
        raise PortError(f"cannot open {api.upper()} MIDI {what}{kind} {name!r}: {one_line(err)}") from None
