"""MIDI ports through mido's python-rtmidi backend, on JACK or ALSA.

API (``api`` is ``'auto'``, ``'jack'`` or ``'alsa'``)::

    resolve_api(api) -> 'jack' | 'alsa'           'auto': JACK if a server answers, else ALSA
    list_ports(api)  -> (inputs, outputs)          port names, tuples of str
    open_input(name=None, api, virtual_name=None, callback=None) -> MidiInput
    open_output(name, api, virtual=None)           -> MidiOutput
    StampedQueue / StampedMessage                  what an input fills: (stamp, message)

Names match case-insensitively by substring: an exact name wins, then a single
substring match; none or several give a one-line :class:`PortError` that lists
the ports there are. Virtual ports belong to the JACK/ALSA client
``live-motion`` (a second one becomes ``live-motion-01``), so a virtual output
``replay`` is seen by others as the input ``live-motion:replay``.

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

Failures of the native layer (no JACK server, no ``/dev/snd/seq``) become one
line: libjack and alsa-lib print to file descriptor 2 from C, so that
descriptor is pointed at ``/dev/null`` while a client is created.
"""
from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import queue
import random
import shutil
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import mido
import rtmidi

from live.errors import PortError
from live.midi.arrival import ArrivalClock

log = logging.getLogger(__name__)

BACKENDS: dict[str, str] = {
    "jack": "mido.backends.rtmidi/UNIX_JACK",
    "alsa": "mido.backends.rtmidi/LINUX_ALSA",
}
API_CHOICES = ("auto", "jack", "alsa")
CLIENT_NAME = "live-motion"
ALSA_SEQ_DEVICE = "/dev/snd/seq"

# What the native layer raises: python-rtmidi's family, and mido's OSError /
# ValueError wrappers around it.
_NATIVE_ERRORS: tuple[type[BaseException], ...] = (rtmidi.RtMidiError, RuntimeError, OSError, ValueError)

_RT_APIS = {"jack": rtmidi.API_UNIX_JACK, "alsa": rtmidi.API_LINUX_ALSA}

_fd_lock = threading.Lock()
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
# How long a closing output waits after its last send: rtmidi's JACK output
# only queues a message for the next process cycle, and closing the port
# first loses it (the last all-notes-off and stop, at exit). A few periods.
OUTPUT_DRAIN_S = 0.1


@contextlib.contextmanager
def _quiet_native_stderr() -> Iterator[None]:
    """Silence C-level writes to fd 2 (libjack / alsa-lib noise) for a moment."""
    with _fd_lock:
        try:
            saved = os.dup(2)
        except OSError:  # no fd 2 at all: nothing to silence
            yield
            return
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, 2)
            finally:
                os.close(devnull)
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text.rstrip(".")


def jack_server_name() -> str:
    return os.environ.get("JACK_DEFAULT_SERVER") or "default"


def jack_server_token() -> tuple[int, int] | None:
    """Identity of the running JACK2 server (its socket's inode and change
    time), None where there is none to see (no server, or PipeWire's JACK,
    which has no such socket). A restarted server has a new token: cheaper to
    watch than any listing, which needs a JACK client."""
    uid = os.getuid() if hasattr(os, "getuid") else 0
    try:
        st = os.stat(f"/dev/shm/jack_{jack_server_name()}_{uid}_0")
    except OSError:
        return None
    return st.st_ino, st.st_ctime_ns


def jack_available() -> bool:
    """True when a JACK server runs. Asked of ``jack_lsp`` in a child process
    when it is installed: only its "server is not running" (``NOT_RUNNING``,
    which it says at once when nothing listens on the server's socket) means
    no server. A probe that got no answer at all (retried, and still timed out
    or collided in jackd) was answered by a live server too busy to finish:
    a daemon on a loaded machine that took that for "no server" quit its
    start-up with its virtual input already open, and a test connecting to
    that input found it gone (tests/test_ports.py, tests/test_faults.py). The open that follows
    tells for certain, in one line, if the server is not usable. Without
    jack_lsp, probed with a client that never starts a server (RtMidi opens
    with JackNoStartServer), with fd 2 silenced. No socket-path guess, so
    PipeWire's JACK counts too."""
    if shutil.which("jack_lsp") is not None:
        out, said_not_running = _jack_lsp_answer()
        return out is not None or not said_not_running
    try:
        with _quiet_native_stderr():
            probe = rtmidi.MidiIn(rtapi=rtmidi.API_UNIX_JACK)
            probe.get_port_count()
            probe.delete()
    except _NATIVE_ERRORS:
        return False
    return True


_jack_lost = threading.Event()   # this process has seen a JACK server go away


def jack_server_lost() -> None:
    """Note that a JACK server went away (or may have): from now on a port is
    checked for a dead server before it is closed (see ``_orphaned``)."""
    _jack_lost.set()


NOT_RUNNING = "server is not running"   # what jack_lsp says when no server answers
LSP_RETRY_S = 0.05                      # the first retry's wait; doubled each time
LSP_TIMEOUT_S = 1.0                     # the first attempt's time to answer; doubled twice
LSP_ATTEMPTS = 5


def _jack_lsp(*flags: str, timeout: float | None = None, attempts: int = LSP_ATTEMPTS) -> str | None:
    """What ``jack_lsp`` prints, None when the server does not answer (or
    jack_lsp is not installed); see ``_jack_lsp_answer``."""
    return _jack_lsp_answer(*flags, timeout=timeout, attempts=attempts)[0]


def _jack_lsp_answer(*flags: str, timeout: float | None = None,
                     attempts: int = LSP_ATTEMPTS) -> tuple[str | None, bool]:
    """What ``jack_lsp`` prints (None if nothing), and whether it said the
    server is not running. That (``NOT_RUNNING``) is final at once. Any other
    failure is retried: two ``jack_lsp`` at once (the daemon's watch and a
    DAW's, or a test's) can collide in jackd, and on a loaded machine jackd
    gives up on a ``jack_lsp`` too slow to answer its notification
    ("NotifyAddClient new_client fails name = lsp") or one hangs; none of
    that is a dead server. Each retry waits a little longer and at a random
    offset, so two pollers fall out of step, and a slow answer gets twice the
    time (``LSP_TIMEOUT_S`` the first)."""
    if shutil.which("jack_lsp") is None:
        return None, False
    timeout = LSP_TIMEOUT_S if timeout is None else timeout
    said_not_running = False
    for attempt in range(attempts):
        if attempt:
            time.sleep(LSP_RETRY_S * 2 ** (attempt - 1) * (0.5 + random.random()))
        try:
            done = subprocess.run(["jack_lsp", *flags], capture_output=True, text=True,
                                  timeout=timeout * 2 ** min(attempt, 2))
        except (OSError, subprocess.TimeoutExpired):
            continue
        if done.returncode == 0:
            return done.stdout, False
        if NOT_RUNNING in done.stdout + done.stderr:
            said_not_running = True
            break
    jack_server_lost()
    return None, said_not_running


def jack_port_names(timeout: float | None = None) -> set[str] | None:
    """The JACK server's port names (every port, audio ones too), asked of
    ``jack_lsp`` in a child process: rtmidi's own listing creates a JACK client
    while holding the GIL (tens of ms), which would stall the daemon's frame
    clock every time a port is looked for. None when the server does not answer."""
    out = _jack_lsp(timeout=timeout)
    if out is None:
        return None
    return {line.strip() for line in out.splitlines() if line.strip()}


def _alsa_unavailable_reason() -> str | None:
    if os.name == "posix" and os.uname().sysname == "Linux" and not os.path.exists(ALSA_SEQ_DEVICE):
        return f"ALSA MIDI is unavailable: {ALSA_SEQ_DEVICE} does not exist (no sound card or snd-seq not loaded)"
    return None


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
    reason = _alsa_unavailable_reason()
    if reason is not None:
        if api == "auto":
            reason += f"; and no JACK server {jack_server_name()!r} is running"
        else:
            reason += "; try --api jack"
        raise PortError(reason)
    return "alsa"


def _backend(api: str) -> tuple[str, Any]:
    chosen = resolve_api(api)
    return chosen, mido.Backend(BACKENDS[chosen], load=True)


def list_ports(api: str = "auto") -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The input and output port names of an API."""
    chosen, backend = _backend(api)
    if chosen == "jack":
        names = jack_midi_ports()
        if names is not None:
            return names
    try:
        with _quiet_native_stderr():
            inputs = backend.get_input_names()
            outputs = backend.get_output_names()
    except _NATIVE_ERRORS as err:
        raise PortError(f"cannot list {chosen.upper()} MIDI ports: {_one_line(err)}") from None
    return tuple(inputs), tuple(outputs)


def jack_midi_ports(timeout: float | None = None) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """JACK's MIDI ports as rtmidi lists them (inputs: ports we can read, i.e.
    JACK outputs; outputs: ports we can write to), asked of ``jack_lsp -p -t``
    in a child process. Through mido and rtmidi a listing creates four JACK
    clients, each holding the GIL for 25-70 ms on a loaded machine (python-rtmidi
    never releases it), so a daemon reopening a port while its frame clock runs
    stalled the frames again and again (tests/test_faults.py). None when
    jack_lsp is missing or fails: rtmidi's listing is the fallback."""
    out = _jack_lsp("-p", "-t", timeout=timeout)
    if out is None:
        return None
    ports: list[list] = []                        # [name, flags, type], in JACK's order
    for line in out.splitlines():
        if not line.strip():
            continue
        if not line[0].isspace():
            ports.append([line.strip(), set(), ""])
        elif ports and line.strip().startswith("properties:"):
            ports[-1][1] = {f.strip() for f in line.split(":", 1)[1].split(",") if f.strip()}
        elif ports:
            ports[-1][2] = line.strip()
    midi = [(name, flags) for name, flags, kind in ports if kind.endswith("raw midi")]
    return (tuple(n for n, flags in midi if "output" in flags),
            tuple(n for n, flags in midi if "input" in flags))


def match_port(wanted: str, names: tuple[str, ...] | list[str], kind: str = "port") -> str:
    """The one name matching ``wanted`` (exact, else case-insensitive substring)."""
    if wanted in names:
        return wanted
    needle = wanted.casefold()
    hits = [n for n in names if needle in n.casefold()]
    if len(hits) == 1:
        return hits[0]
    listing = ", ".join(repr(n) for n in names) if names else "none"
    if not hits:
        raise PortError(f"no MIDI {kind} matches {wanted!r}; available: {listing}")
    raise PortError(f"{wanted!r} matches several MIDI {kind}s ({', '.join(map(repr, hits))}); be more specific")


# --- the stamped queue the input callback fills ------------------------------


@dataclass(frozen=True, slots=True)
class StampedMessage:
    """A received message and its arrival time on ``time.perf_counter``."""

    time: float
    message: mido.Message


class StampedQueue:
    """Received messages with their arrival times, oldest first.

    An input puts ``(stamp, message)`` with :meth:`put` (stamps on ``clock``);
    calling the queue (``q(msg)``) stamps the message now (a file player, a
    test). Neither raises. A worker drains it with :meth:`get` or
    :meth:`drain`. Unbounded: a message is never lost here (a stalled worker
    is the worker's problem).
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self._queue: queue.SimpleQueue[StampedMessage] = queue.SimpleQueue()
        self.clock = clock
        self.failures = 0  # messages that could not be enqueued (should stay 0)

    def __call__(self, message: mido.Message) -> None:
        try:
            self._queue.put(StampedMessage(self.clock(), message))
        except Exception:  # noqa: BLE001 - never raise into a source's thread
            self.failures += 1

    def put(self, stamp: float, message: mido.Message) -> None:
        """Enqueue a message stamped already (on this queue's clock)."""
        try:
            self._queue.put(StampedMessage(stamp, message))
        except Exception:  # noqa: BLE001 - never raise into the input thread
            self.failures += 1

    def get(self, timeout: float | None = None) -> StampedMessage | None:
        """The next message, waiting up to ``timeout`` s; None if none came."""
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self) -> list[StampedMessage]:
        """Every message waiting now, oldest first, without blocking."""
        out: list[StampedMessage] = []
        get = self._queue.get_nowait
        while True:
            try:
                out.append(get())
            except queue.Empty:
                return out

    def __len__(self) -> int:
        return self._queue.qsize()

    def __bool__(self) -> bool:
        # mido tests ``if callback:``; an empty queue must still count as one.
        return True


# --- ports -------------------------------------------------------------------


class _Port:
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
        return _orphaned(self.api, self.own, self._server)

    def _before_close(self) -> None:
        """What must happen before a live port closes (an output's last sends)."""

    def close(self) -> None:
        if self.closed:
            return
        if self.orphaned:
            self._abandoned = _abandon(self._port)
            return
        self._before_close()
        with contextlib.suppress(*_NATIVE_ERRORS), _quiet_native_stderr():
            self._port.close()

    def __enter__(self):  # noqa: ANN204 - returns the subclass
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        kind = "virtual " if self.virtual else ""
        return f"<{type(self).__name__} {kind}{self.name!r} ({self.api})>"


class _PolledPort:
    """A python-rtmidi input with no callback, shaped as mido's port is to
    :class:`_Port` (``name``, ``closed``, ``close``)."""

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


class MidiInput(_Port):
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
            self._abandoned = _abandon(self._port)
            return
        super().close()


class MidiOutput(_Port):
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
        except _NATIVE_ERRORS as err:
            if self.send_failures == 0:
                log.warning("MIDI output %s: send failed: %s", self.name, _one_line(err))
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
        full = _new_port_name(before, list_ports(chosen)[1], virtual_name)
        return MidiInput(port, chosen, True, callback, full)
    inputs, _ = list_ports(chosen)
    if not inputs:
        raise PortError(f"no {chosen.upper()} MIDI input ports; start your sequencer, "
                        "or open a virtual input for it to connect to")
    target = inputs[0] if name is None else match_port(name, inputs, "input port")
    listed = jack_port_names() if chosen == "jack" else None
    port = _open_polled(chosen, target, virtual=False)
    return MidiInput(port, chosen, False, callback, own=_own_port(listed))


def _open_polled(api: str, name: str, virtual: bool) -> _PolledPort:
    """A python-rtmidi input with no callback: ``name`` an existing port
    (one rtmidi lists) or, ``virtual``, a port ``live-motion:NAME`` to open.
    A named port's client keeps python-rtmidi's default name, as through mido."""
    what = "virtual input" if virtual else "input"
    try:
        with _quiet_native_stderr():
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
    except _NATIVE_ERRORS as err:
        raise PortError(f"cannot open {api.upper()} MIDI {what} {name!r}: {_one_line(err)}") from None
    return _PolledPort(rt, name)


def open_output(name: str, api: str = "auto", virtual: bool | None = None) -> MidiOutput:
    """Open an output port.

    ``virtual=False``: ``name`` must match an existing output port.
    ``virtual=True``: open a virtual output ``live-motion:NAME`` that others
    connect to. ``None`` (default): an existing port if ``name`` matches one,
    else a virtual one (``port.virtual`` says which).
    """
    chosen, backend = _backend(api)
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
            return MidiOutput(port, chosen, False, own=_own_port(before))
    before = set(list_ports(chosen)[0])
    port = _open(backend.open_output, chosen, name, "output", virtual=True, client_name=CLIENT_NAME)
    return MidiOutput(port, chosen, True, _new_port_name(before, list_ports(chosen)[0], name))


def _own_port(before: set[str] | None) -> str | None:
    """The port a client just registered on JACK: the one name jack_lsp lists
    now that it did not before (None if that is not clear)."""
    if before is None:
        return None
    fresh = (jack_port_names() or set()) - before
    return fresh.pop() if len(fresh) == 1 else None


def _orphaned(api: str, own: str | None, server: tuple[int, int] | None) -> bool:
    """A JACK port whose server died (restarted, or gone with its socket).

    JACK2's server socket tells without a client (``jack_server_token``): a
    port is orphaned when the server it was opened on is no longer the one
    there. (A server killed with SIGKILL leaves its socket behind, so one that
    is simply down passes for alive until a new one starts; closing then costs
    time, never a crash, as no client of a new server exists yet.) Without a
    token (PipeWire's JACK) ask ``jack_lsp`` for the port, but only once this
    process has seen a server go away (``jack_server_lost``): the jack_lsp
    client joining the graph while another client of this process closes lost
    MIDI arriving at a third (tests/test_daemon_jack.py's thru test)."""
    if api != "jack":
        return False
    if server is not None:
        return jack_server_token() != server
    if own is None or not _jack_lost.is_set() or shutil.which("jack_lsp") is None:
        return False
    names = jack_port_names()
    return names is None or own not in names


def _abandon(port: Any) -> bool:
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


def _new_port_name(before: set[str], after: tuple[str, ...], short: str) -> str | None:
    """The name a just-opened virtual port shows to others (it may get a
    numbered client name such as ``live-motion-01``)."""
    fresh = [n for n in after if n not in before]
    for n in fresh:
        if n.endswith(":" + short) or n.endswith(short):
            return n
    return fresh[0] if len(fresh) == 1 else None


def _open(opener: Callable[..., Any], api: str, name: str, kind: str, **kwargs: Any) -> Any:
    try:
        with _quiet_native_stderr():
            return opener(name, **kwargs)
    except _NATIVE_ERRORS as err:
        what = "virtual " if kwargs.get("virtual") else ""
        raise PortError(f"cannot open {api.upper()} MIDI {what}{kind} {name!r}: {_one_line(err)}") from None
