"""Where the daemon's MIDI comes from: a port (named or virtual, reopened when
it comes back) or a MIDI file played in real time, as a sequencer would.

Every source delivers to a ``StampedQueue`` from its own thread: a file
source calls it (``q(message)``: stamped as it is played), a port source's
input thread puts ``(stamp, message)`` with the time each message reached
JACK or ALSA (live.midi.ports). Sources never raise into the daemon after
they started: a vanished port is logged once and retried.
"""
from __future__ import annotations

import logging
import shutil
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mido

from live.errors import LiveMotionError, PortError
from live.midi.apis import list_ports
from live.midi.file_player import play, schedule
from live.midi.jack_probe import (
    jack_midi_ports,
    jack_port_names,
    jack_server_lost,
    jack_server_token,
)
from live.midi.polled_input import MidiInput, open_input
from live.midi.smf import MidiData, read_midi
from live.midi.song import resolve_path

log = logging.getLogger(__name__)
RETRY_S = 0.5
LISTING_EVERY = 2      # watch ticks between listings of a named port's server


def file_schedule(data: MidiData, speed: float = 1.0) -> tuple[tuple[float, mido.Message], ...]:
    """The player's schedule (Start, 24-ppqn Clock, the file, Stop) plus the
    file's tempo and metre, which only an in-process source can pass on."""
    metas = [(e.time_s / speed, e.message) for e in data.events
             if e.message.type in ("set_tempo", "time_signature")]
    metas = [(t, m.copy(tempo=max(1, round(m.tempo / speed))) if m.type == "set_tempo" else m)
             for t, m in metas]
    merged = list(schedule(data, speed=speed, clock=True)) + metas
    merged.sort(key=lambda pair: pair[0])  # stable: at equal times the player's order stays
    return tuple(merged)


@dataclass(frozen=True, slots=True)
class SourceInfo:
    kind: str          # "file", "port", "virtual"
    name: str


class FileSource:
    """Play a MIDI file (or ``demo``) into ``callback`` in real time."""

    def __init__(self, path: str | Path, callback: Callable[[mido.Message], None],
                 speed: float = 1.0, loop: bool = False, lead_s: float = 0.2) -> None:
        self.path = str(path)
        self.data = read_midi(resolve_path(path))
        self.events = file_schedule(self.data, speed)
        self.duration_s = self.events[-1][0] if self.events else 0.0
        self.info = SourceInfo("file", self.path)
        self._callback = callback
        self._loop = loop
        self._lead_s = lead_s
        self._stop = threading.Event()
        self.done = threading.Event()
        self._thread: threading.Thread | None = None
        self.t0: float | None = None   # perf_counter time of the file's 0 s (first pass)

    def start(self) -> FileSource:
        self._thread = threading.Thread(target=self._run, name="file-source", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                report = play(self.events, self._callback, stop=self._stop, lead_s=self._lead_s)
                if self.t0 is None:
                    self.t0 = report.t0
                if not self._loop or report.interrupted:
                    break
        except Exception:  # noqa: BLE001 - a source must not take the daemon down
            log.exception("file source stopped")
        finally:
            self.done.set()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)


def port_present(api: str, name: str, virtual: bool) -> bool:
    if api == "jack" and shutil.which("jack_lsp"):
        names = jack_port_names()
        return names is not None and name in names
    try:  # ALSA: rtmidi's listing is cheap there (no server round trip)
        inputs, outputs = list_ports(api)
    except LiveMotionError:
        return False
    # a virtual input is listed among the outputs others can write to
    return name in (outputs if virtual else inputs)


class PortSource:
    """An input port, opened now and reopened whenever it vanishes and returns.

    ``name``: any unique part of an existing port's name (None: the first);
    ``virtual_name``: a virtual input for a DAW to connect to instead.
    """

    def __init__(self, callback: Callable[[mido.Message], None], name: str | None = None,
                 virtual_name: str | None = None, api: str = "auto",
                 on_lost: Callable[[], None] | None = None,
                 on_back: Callable[[], None] | None = None) -> None:
        self._callback = callback
        # called in the watch thread: after the lost port is closed and before
        # anything is reopened (the daemon lets go of its MIDI thru output
        # there), and once the input is back
        self._on_lost, self._on_back = on_lost, on_back
        self._name = name
        self._virtual = virtual_name
        self._api = api
        self._port: MidiInput | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.reconnects = 0
        self.losses = 0
        self._opened_api: str | None = None   # what the first open resolved "auto" to
        self._token: tuple[int, int] | None = None   # the JACK server the port lives on
        self._ticks = 0
        self.info = SourceInfo("virtual" if virtual_name else "port", virtual_name or name or "")
        self.done = threading.Event()   # never set: a port source runs until closed

    @property
    def port_name(self) -> str | None:
        return self._port.name if self._port is not None else None

    def start(self) -> PortSource:
        self._port = self._open()          # the first open fails loudly (a clear PortError)
        self._opened_api = self._port.api
        self._token = jack_server_token() if self._port.api == "jack" else None
        self.info = SourceInfo(self.info.kind, self._port.name)
        self._thread = threading.Thread(target=self._watch, name="port-watch", daemon=True)
        self._thread.start()
        return self

    def _open(self) -> MidiInput:
        return open_input(self._name, api=self._api, virtual_name=self._virtual,
                          callback=self._callback)

    def _present(self) -> bool:
        port = self._port
        if port is None or port.closed:
            return False
        if port.api == "jack" and self._token is not None:
            if jack_server_token() != self._token:
                return False               # the server died or was restarted
            if port.virtual:
                return True                # our own port lives as long as its server
            self._ticks += 1
            if self._ticks % LISTING_EVERY:
                return True                # a named port: listed once a second (a child process)
        return port_present(port.api, port.name, virtual=port.virtual)

    def _worth_trying(self) -> bool:
        """Whether reopening can succeed now, asked of ``jack_lsp`` on JACK.

        An attempt goes through rtmidi, whose every call holds the GIL while it
        creates a JACK client (25-70 ms each on a loaded machine); retried blindly
        every RETRY_S, it stalled the frame clock by 50-140 ms twice a second for
        as long as a named port stayed away (tests/test_faults.py). So wait until
        the server answers and, for a named port, until a port of that name is listed."""
        if self._opened_api != "jack" or not shutil.which("jack_lsp"):
            return True                    # ALSA: a listing is cheap there; just try
        listing = jack_midi_ports()
        if listing is None:
            return False                   # the server is down
        if self._name is None or self._virtual is not None:
            return True
        needle = self._name.casefold()
        return any(needle in name.casefold() for name in listing[0])   # ports to read from

    def _watch(self) -> None:
        while not self._stop.wait(RETRY_S):
            try:
                if self._present():
                    continue
                if self._port is not None:
                    self.losses += 1
                    jack_server_lost()   # maybe the server went (live.midi.open_port checks before closing)
                    log.warning("MIDI input %r is gone; retrying every %.1f s", self.info.name, RETRY_S)
                    self._port.close()
                    self._port = None
                    self._tell(self._on_lost)
                if not self._worth_trying():
                    continue
                try:
                    self._port = self._open()
                except PortError:
                    continue
                self._token = jack_server_token() if self._port.api == "jack" else None
                self.reconnects += 1
                log.warning("MIDI input %r is back", self._port.name)
                self._tell(self._on_back)
            except Exception:  # noqa: BLE001 - keep watching whatever the backend does
                log.exception("port watch")

    @staticmethod
    def _tell(hook: Callable[[], None] | None) -> None:
        if hook is None:
            return
        try:
            hook()
        except Exception:  # noqa: BLE001 - a hook must not stop the watch
            log.exception("port watch hook")

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._port is not None:
            self._port.close()
            self._port = None
