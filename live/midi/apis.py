"""The two MIDI APIs (JACK, ALSA) through mido's python-rtmidi backend:
which one to use, and the ports it lists."""
from __future__ import annotations

from typing import Any

import mido
import rtmidi

from live.errors import PortError
from live.midi.alsa import alsa_unavailable_reason
from live.midi.jack_probe import jack_available, jack_midi_ports, jack_server_name
from live.midi.native import NATIVE_ERRORS, one_line, quiet_native_stderr

BACKENDS: dict[str, str] = {
    "jack": "mido.backends.rtmidi/UNIX_JACK",
    "alsa": "mido.backends.rtmidi/LINUX_ALSA",
}
API_CHOICES = ("auto", "jack", "alsa")


def resolve_api(api: str = "auto") -> str:
    """``'jack'`` or ``'alsa'`` for a requested API; PortError if none can work."""
    if api not in API_CHOICES:
        raise PortError(f"unknown MIDI API {api!r}: choose one of {', '.join(API_CHOICES)}")
    compiled = set(rtmidi.get_compiled_api())
    if api == "jack" or (api == "auto" and jack_available()):
        if rtmidi.API_UNIX_JACK not in compiled:
            raise PortError("this python-rtmidi was built without JACK support")
        if api == "jack" and not jack_available():
            raise PortError(f"JACK MIDI is unavailable: no JACK server {jack_server_name()!r} is running")
        return "jack"
    if rtmidi.API_LINUX_ALSA not in compiled:
        raise PortError("no MIDI API available: no JACK server is running and ALSA is not compiled in")
    reason = alsa_unavailable_reason()
    if reason is not None:
        if api == "auto":
            reason += f"; and no JACK server {jack_server_name()!r} is running"
        else:
            reason += "; try --api jack"
        raise PortError(reason)
    return "alsa"


def mido_backend(api: str) -> tuple[str, Any]:
    chosen = resolve_api(api)
    return chosen, mido.Backend(BACKENDS[chosen], load=True)


def list_ports(api: str = "auto") -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The input and output port names of an API."""
    chosen, backend = mido_backend(api)
    if chosen == "jack":
        names = jack_midi_ports()
        if names is not None:
            return names
    try:
        with quiet_native_stderr():
            inputs = backend.get_input_names()
            outputs = backend.get_output_names()
    except NATIVE_ERRORS as err:
        raise PortError(f"cannot list {chosen.upper()} MIDI ports: {one_line(err)}") from None
    return tuple(inputs), tuple(outputs)
