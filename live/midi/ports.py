"""MIDI ports through mido's python-rtmidi backend, on JACK or ALSA.

API (``api`` is ``'auto'``, ``'jack'`` or ``'alsa'``)::

    resolve_api(api) -> 'jack' | 'alsa'           'auto': JACK if a server answers, else ALSA
    list_ports(api)  -> (inputs, outputs)          port names, tuples of str
    open_input(name=None, api, virtual_name=None, callback=None) -> MidiInput
    open_output(name, api, virtual=None)           -> MidiOutput
    StampedQueue / StampedMessage                  what the input callback fills

Names match case-insensitively by substring: an exact name wins, then a single
substring match; none or several give a one-line :class:`PortError` that lists
the ports there are. Virtual ports belong to the JACK/ALSA client
``live-motion`` (a second one becomes ``live-motion-01``), so a virtual output
``replay`` is seen by others as the input ``live-motion:replay``.

The input callback runs in rtmidi's thread. mido sets ``msg.time = 0``, so the
callback stamps the message with ``time.perf_counter()`` on arrival, puts it on
a :class:`StampedQueue` and does nothing else; it never raises (STYLE §1).
A worker thread drains the queue.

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

_fd_lock = threading.Lock()
CALLBACK_DRAIN_S = 0.05   # how long a closing input lets an in-flight callback finish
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
    """True when a JACK server answers. Asked of ``jack_lsp`` in a child process
    when it is installed (retried: one collision in jackd must not pass for a
    dead server, and under load an rtmidi probe times out); else probed with a
    client that never starts a server (RtMidi opens with JackNoStartServer),
    with fd 2 silenced. No socket-path guess, so PipeWire's JACK counts too."""
    if shutil.which("jack_lsp") is not None:
        return _jack_lsp() is not None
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


def _jack_lsp(*flags: str, timeout: float = 1.0, attempts: int = 3) -> str | None:
    """What ``jack_lsp`` prints, None when the server does not answer (or
    jack_lsp is not installed). Tried up to three times: two ``jack_lsp`` at
    once (the daemon's watch and a DAW's, or a test's) can collide in jackd
    ("NotifyAddClient new_client fails name = lsp") and fail, or rarely hang,
    and one such failure must not pass for a dead server. A dead server is
    quick to refuse, so the retries cost a few ms."""
    if shutil.which("jack_lsp") is None:
        return None
    for attempt in range(attempts):
        if attempt:
            time.sleep(0.05)
        try:
            done = subprocess.run(["jack_lsp", *flags], capture_output=True, text=True,
                                  timeout=timeout)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if done.returncode == 0:
            return done.stdout
    jack_server_lost()
    return None


def jack_port_names(timeout: float = 1.0) -> set[str] | None:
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


def jack_midi_ports(timeout: float = 1.0) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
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
    """The input callback: stamps each message on arrival and enqueues it.

    Calling the queue (``q(msg)``) is the callback; it does only that and never
    raises. A worker drains it with :meth:`get` or :meth:`drain`. Unbounded: a
    message is never lost here (a stalled worker is the worker's problem).
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self._queue: queue.SimpleQueue[StampedMessage] = queue.SimpleQueue()
        self._clock = clock
        self.failures = 0  # callback calls that could not enqueue (should stay 0)

    def __call__(self, message: mido.Message) -> None:
        try:
            self._queue.put(StampedMessage(self._clock(), message))
        except Exception:  # noqa: BLE001 - never raise into rtmidi's thread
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
        """What must happen before the port closes (an input drops its callback)."""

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


class MidiInput(_Port):
    """An open input port. Use as a context manager; :meth:`close` removes the
    callback before the port closes."""

    def __init__(self, port: Any, api: str, virtual: bool, callback: Callable[[mido.Message], None],
                 full_name: str | None = None, own: str | None = None) -> None:
        super().__init__(port, api, virtual, full_name, own)
        self.callback = callback

    @property
    def queue(self) -> StampedQueue | None:
        """The StampedQueue the callback fills, if the callback is one."""
        return self.callback if isinstance(self.callback, StampedQueue) else None

    def _before_close(self) -> None:
        with contextlib.suppress(*_NATIVE_ERRORS):
            self._port.callback = None  # stop calls from rtmidi's thread first
        # A call already under way in JACK's process thread may be waiting for
        # the GIL; closing now (python-rtmidi keeps the GIL while libjack joins
        # that thread) would deadlock. Let it finish first.
        time.sleep(CALLBACK_DRAIN_S)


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
    ``callback`` (rtmidi's thread; must only stamp and enqueue): default a new
    :class:`StampedQueue`, available as ``port.queue``.
    """
    if name is not None and virtual_name is not None:
        raise PortError("give either an input port name or a virtual port name, not both")
    chosen, backend = _backend(api)
    callback = callback if callback is not None else StampedQueue()
    if virtual_name is not None:
        before = set(list_ports(chosen)[1])
        port = _open(backend.open_input, chosen, virtual_name, "input", virtual=True,
                     client_name=CLIENT_NAME, callback=callback)
        full = _new_port_name(before, list_ports(chosen)[1], virtual_name)
        return MidiInput(port, chosen, True, callback, full)
    inputs, _ = list_ports(chosen)
    if not inputs:
        raise PortError(f"no {chosen.upper()} MIDI input ports; start your sequencer, "
                        "or open a virtual input for it to connect to")
    target = inputs[0] if name is None else match_port(name, inputs, "input port")
    # No client_name here: given one, mido opens a *virtual* port even for an input.
    listed = jack_port_names() if chosen == "jack" else None
    port = _open(backend.open_input, chosen, target, "input", callback=callback)
    return MidiInput(port, chosen, False, callback, own=_own_port(listed))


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
