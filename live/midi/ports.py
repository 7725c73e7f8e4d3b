"""MIDI ports through mido's python-rtmidi backend, on JACK or ALSA: the
public API, kept importable from here; each piece lives in the module named
beside it.

API (``api`` is ``'auto'``, ``'jack'`` or ``'alsa'``)::

    resolve_api(api) -> 'jack' | 'alsa'           'auto': JACK if a server answers, else ALSA  (apis)
    list_ports(api)  -> (inputs, outputs)          port names, tuples of str                    (apis)
    open_input(name=None, api, virtual_name=None, callback=None) -> MidiInput                   (polled_input)
    open_output(name, api, virtual=None)           -> MidiOutput                                (output_port)
    StampedQueue / StampedMessage                  what an input fills: (stamp, message)        (stamped_queue)

Names match as live.midi.port_names says; an input is polled by a thread of
this process as live.midi.polled_input says; the JACK server is probed
through ``jack_lsp`` (live.midi.jack_probe), ALSA's device checked
(live.midi.alsa), and the native layer's failures made one line
(live.midi.native).
"""
from __future__ import annotations

from live.midi.apis import API_CHOICES, list_ports, resolve_api
from live.midi.output_port import MidiOutput, open_output
from live.midi.polled_input import MidiInput, open_input
from live.midi.stamped_queue import StampedMessage, StampedQueue

__all__ = [
    "API_CHOICES",
    "MidiInput",
    "MidiOutput",
    "StampedMessage",
    "StampedQueue",
    "list_ports",
    "open_input",
    "open_output",
    "resolve_api",
]
