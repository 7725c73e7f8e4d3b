"""An input port polled by a thread of this process (``midi-in``).

An input runs no Python in JACK's process thread: a Python callback there
takes the GIL for every message, and while it waits for it the client misses
JACK cycles and loses their MIDI under a flood (where ``jack_midi_dump`` loses
none). mido's rtmidi backend always installs such a callback, so inputs are
python-rtmidi ``MidiIn`` ports with none: rtmidi's C++ process callback puts
each message on its own ring (``INPUT_QUEUE_LIMIT`` deep), and a thread of
this process (``midi-in``) polls it every ``POLL_S``. Each message is
stamped with its arrival time on the queue's clock (``time.perf_counter``), rebuilt from rtmidi's
delta times (live.midi.arrival), and handed on as ``(stamp, message)`` to a
:class:`StampedQueue` (a plain callable gets the message alone). mido's
``msg.time`` stays 0: the stamp is the time. A worker thread drains the queue.
"""
from __future__ import annotations

import contextlib
import ctypes
import logging
import threading
import time
from collections.abc import Callable

import mido
import rtmidi

from live.errors import PortError
from live.midi.apis import list_ports, resolve_api
from live.midi.arrival import ArrivalClock
from live.midi.jack_probe import jack_port_names, own_port
from live.midi.native import NATIVE_ERRORS, one_line, quiet_native_stderr
from live.midi.open_port import OpenPort, abandon_port
from live.midi.port_names import CLIENT_NAME, match_port, new_port_name
from live.midi.stamped_queue import StampedQueue

log = logging.getLogger(__name__)

_RT_APIS = {"jack": rtmidi.API_UNIX_JACK, "alsa": rtmidi.API_LINUX_ALSA}

# rtmidi's ring of received messages: 13 s of a 5000 messages/s flood if the
# polling thread stalls (a full ring drops, with a line from RtMidi on fd 2)
INPUT_QUEUE_LIMIT = 65536
# The input thread polls every POLL_S. Each wake-up costs 35-70 us of CPU on a
# virtual machine whatever the thread does, and the poll only delays when a
# message is handed on, not its stamp (rebuilt from rtmidi's delta times): the
# worker needs a note by the time its chord and beat windows close (live
# follow, 40 ms by default) or its segment is due (the score planner, about a
# look-ahead later), so 5 ms is soon enough, and polling faster after a
# message (a chord, a flood) gains nothing a ring 65536 deep needs. Cues still
# leave one look-ahead after their notes to a few ms (tests/test_daemon_jack.py).
POLL_S = 0.005
POLL_STOP_S = 5.0         # how long a closing input waits for its thread to deliver what is queued
ACTIVE_SENSING = 0xFE     # dropped, as mido did (rtmidi is told to keep it: see _open_polled)
PR_SET_TIMERSLACK = 29


class _PolledPort:
    """A python-rtmidi input with no callback, shaped as mido's port is to
    :class:`OpenPort` (``name``, ``closed``, ``close``)."""

    def __init__(self, rt: rtmidi.MidiIn, name: str) -> None:
        self.rt = rt
        self.name = name
        self.closed = False

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.rt.close_port()
            self.rt.delete()


def _fine_timer_slack() -> None:
    """Cut this thread's timer slack to 1 us: Linux's default 50 us would add
    a quarter to every 0.2 ms poll."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).prctl(PR_SET_TIMERSLACK, 1000)


class MidiInput(OpenPort):
    """An open input port and its polling thread (see the module's notes).
    Use as a context manager; :meth:`close` stops the thread, delivers what is
    still queued, then closes the port."""

    def __init__(self, port: _PolledPort, api: str, virtual: bool,
                 callback: Callable[[mido.Message], None],
                 full_name: str | None = None, own: str | None = None) -> None:
        super().__init__(port, api, virtual, full_name, own)
        self.callback = callback
        self.arrival = ArrivalClock()
        self.poll_failures = 0
        self._polling = True
        self._thread = threading.Thread(target=self._poll, name="midi-in", daemon=True)
        self._thread.start()

    @property
    def queue(self) -> StampedQueue | None:
        """The StampedQueue the port fills, if the callback is one."""
        return self.callback if isinstance(self.callback, StampedQueue) else None

    def _poll(self) -> None:
        _fine_timer_slack()
        stamped = self.queue
        clock = stamped.clock if stamped is not None else time.perf_counter
        get = self._port.rt.get_message
        empty = clock()
        while True:
            # take all there is first, each with the time it was seen; parse after
            batch: list[tuple[list[int], float, float]] = []
            while True:
                before = clock()
                try:
                    item = get()
                except Exception:  # noqa: BLE001 - the thread must outlive any backend error
                    item = None
                    self.poll_failures += 1
                    if self.poll_failures == 1:
                        log.exception("MIDI input %s: poll failed", self.name)
                if item is None:
                    break
                batch.append((item[0], item[1], clock()))
            if batch:
                self.arrival, stamps = self.arrival.stamps([(delta, seen) for _, delta, seen in batch],
                                                           empty)
                for (data, _, _), stamp in zip(batch, stamps, strict=True):
                    self._deliver(stamped, stamp, data)
            empty = before
            if not self._polling:
                return            # stopped, and the ring found empty after that
            if not batch:
                time.sleep(POLL_S)

    def _deliver(self, stamped: StampedQueue | None, stamp: float, data: list[int]) -> None:
        if not data or data[0] == ACTIVE_SENSING:
            return
        try:
            message = mido.Message.from_bytes(data)
        except ValueError:
            return                # malformed bytes: dropped, as mido's callback did
        if stamped is not None:
            stamped.put(stamp, message)
        else:
            self._call(message)

    def _call(self, message: mido.Message) -> None:
        try:
            self.callback(message)
        except Exception:  # noqa: BLE001 - a callback must not stop the input
            self.poll_failures += 1

    def close(self) -> None:
        if self.closed:
            return
        self._polling = False      # the thread delivers what is queued, then ends
        if self._thread is not threading.current_thread():
            self._thread.join(POLL_STOP_S)
        if self._thread.is_alive():
            # freeing the port under a poll in progress would crash: keep it
            log.warning("MIDI input %s: its thread did not stop; the port stays open", self.name)
            self._abandoned = abandon_port(self._port)
            return
        super().close()


def open_input(
    name: str | None = None,
    api: str = "auto",
    virtual_name: str | None = None,
    callback: Callable[[mido.Message], None] | None = None,
) -> MidiInput:
    """Open an input port and start delivering to ``callback``.

    ``name``: substring of an existing input port (None: the first one).
    ``virtual_name``: instead, open a virtual input ``live-motion:NAME`` that a
    DAW or ``live-motion replay --to NAME`` connects to.
    ``callback``: a :class:`StampedQueue` (default a new one, available as
    ``port.queue``) gets ``(stamp, message)``; any other callable the
    message alone, from the port's ``midi-in`` thread.
    """
    if name is not None and virtual_name is not None:
        raise PortError("give either an input port name or a virtual port name, not both")
    chosen = resolve_api(api)
    callback = callback if callback is not None else StampedQueue()
    if virtual_name is not None:
        before = set(list_ports(chosen)[1])
        port = _open_polled(chosen, virtual_name, virtual=True)
        full = new_port_name(before, list_ports(chosen)[1], virtual_name)
        return MidiInput(port, chosen, True, callback, full)
    inputs, _ = list_ports(chosen)
    if not inputs:
        raise PortError(f"no {chosen.upper()} MIDI input ports; start your sequencer, "
                        "or open a virtual input for it to connect to")
    target = inputs[0] if name is None else match_port(name, inputs, "input port")
    listed = jack_port_names() if chosen == "jack" else None
    port = _open_polled(chosen, target, virtual=False)
    return MidiInput(port, chosen, False, callback, own=own_port(listed))


def _open_polled(api: str, name: str, virtual: bool) -> _PolledPort:
    """A python-rtmidi input with no callback: ``name`` an existing port
    (one rtmidi lists) or, ``virtual``, a port ``live-motion:NAME`` to open.
    A named port's client keeps python-rtmidi's default name, as through mido."""
    what = "virtual input" if virtual else "input"
    try:
        with quiet_native_stderr():
            client = {"name": CLIENT_NAME} if virtual else {}
            rt = rtmidi.MidiIn(_RT_APIS[api], queue_size_limit=INPUT_QUEUE_LIMIT, **client)
            try:
                if virtual:
                    rt.open_virtual_port(name)
                else:
                    names = rt.get_ports()
                    if name not in names:
                        raise OSError(f"unknown port {name!r}")
                    rt.open_port(names.index(name))
                # Keep every type: rtmidi takes each delta from the event before,
                # ignored ones included, so dropping any there would lose time.
                rt.ignore_types(sysex=False, timing=False, active_sense=False)
            except BaseException:
                rt.delete()
                raise
    except NATIVE_ERRORS as err:
        raise PortError(f"cannot open {api.upper()} MIDI {what} {name!r}: {one_line(err)}") from None
    return _PolledPort(rt, name)
