"""Output sinks of the live daemon: UDP (VMC, plain OSC) and MIDI thru.

Each sink owns one thread and has the same lifecycle::

    with VmcSink(rig, "127.0.0.1", 39539) as vmc:     # start() ... close()
        vmc.submit(pose, t)                            # never blocks, never raises on the network
        vmc.stats()                                    # -> SinkStats

A UDP sink keeps a one-slot mailbox: :meth:`UdpSink.submit` replaces the
frame waiting there (the stale one is dropped and counted), so a slow or
absent receiver never delays the frame clock or another sink. Encoding runs
in the sink's thread, at once; a frame submitted with a due time ``at`` then
waits for it, so frames computed ahead leave on the grid however many
avatars there are. Events (notes, beats) go through a bounded FIFO beside
the mailbox (:meth:`UdpSink.post`) and are never replaced by newer ones. The
socket is a connected, non-blocking UDP socket: a full send buffer
(``EAGAIN``) drops the rest of that frame, and the ICMP "port unreachable"
that comes back when nobody listens (``ECONNREFUSED`` on a later send) is
counted, never raised.

:class:`MidiThru` forwards messages to a MIDI output ``delay_s`` after their
arrival stamps (the look-ahead, DESIGN §7), on a heap of absolute deadlines
served by its thread; sends are spaced by ``min_gap_s`` (JACK drops bursts),
and closing releases every note it left sounding.
"""
from __future__ import annotations

import heapq
import itertools
import logging
import math
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mido
import numpy as np

from live.errors import PortError
from live.midi.file_player import DEFAULT_MIN_GAP_S, release_messages
from live.output.osc_plain import PlainOscEncoder
from live.output.vmc import DEFAULT_BUNDLE_LIMIT, VmcEncoder

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SinkStats:
    """Counters of one UDP sink. ``dropped`` frames were replaced in the
    mailbox before the thread took them; ``refused`` counts ICMP port
    unreachable reports (no receiver); ``would_block`` frames cut short by a
    full send buffer; ``errors`` other socket or encoding failures."""

    name: str
    submitted: int
    sent: int
    dropped: int
    datagrams: int
    bytes: int
    refused: int
    would_block: int
    errors: int
    events_sent: int
    events_dropped: int
    late_p99_ms: float = 0.0   # a timed frame's send after its due time, recent frames
    late_max_ms: float = 0.0


def _stop_thread(sink: Any, timeout: float) -> bool:
    """Tell a sink's thread to stop (``_stop`` under ``_cond``) and join it;
    False if it was not running."""
    thread = sink._thread
    if thread is None:
        return False
    with sink._cond:
        sink._stop = True
        sink._cond.notify_all()
    thread.join(timeout)
    if thread.is_alive():
        log.warning("%s: thread did not stop within %.1f s", thread.name, timeout)
    sink._thread = None
    return True


class UdpSink:
    """A UDP sender with its own thread, a latest-frame mailbox and an event FIFO.

    ``encode(frame) -> datagrams`` turns what :meth:`submit` was given into
    datagrams, in the sink's thread."""

    def __init__(self, host: str, port: int, encode: Callable[[Any], Sequence[bytes]],
                 name: str = "udp", max_events: int = 4096,
                 now: Callable[[], float] = time.perf_counter) -> None:
        self.host, self.port, self.name = host, int(port), name
        self._encode = encode
        self._cond = threading.Condition()
        self._slot: Any = None
        self._slot_at: float | None = None
        self._has_frame = False
        self._late: deque[float] = deque(maxlen=4096)
        # (due time, sequence, datagram): events go out at their own time, not
        # with the next frame, so a beat cue is as punctual as the clock
        self._events: list[tuple[float, int, bytes]] = []
        self._event_seq = itertools.count()
        self._max_events = max_events
        self._now = now
        self._stop = False
        self._thread: threading.Thread | None = None
        self._sock: socket.socket | None = None
        self._n = dict.fromkeys(("submitted", "sent", "dropped", "datagrams", "bytes", "refused",
                                 "would_block", "errors", "events_sent", "events_dropped"), 0)
        self._logged: set[str] = set()

    # --- lifecycle -------------------------------------------------------------

    def start(self) -> UdpSink:
        if self._thread is not None:
            return self
        try:
            infos = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_DGRAM)
        except (socket.gaierror, UnicodeError) as err:
            raise PortError(f"{self.name}: cannot resolve host {self.host!r}: {err}") from None
        family, kind, proto, _, address = infos[0]
        sock = socket.socket(family, kind, proto)
        try:
            sock.setblocking(False)
            sock.connect(address)  # connected: ICMP errors come back as ECONNREFUSED
        except OSError as err:
            sock.close()
            raise PortError(f"{self.name}: cannot send to {self.host}:{self.port}: {err.strerror or err}") from None
        self._sock = sock
        self._stop = False
        self._thread = threading.Thread(target=self._run, name=f"sink-{self.name}", daemon=True)
        self._thread.start()
        return self

    def close(self, timeout: float = 2.0) -> None:
        """Stop the thread (it sends what is waiting first), join it, close the socket."""
        if not _stop_thread(self, timeout):
            return
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> UdpSink:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- producer side (any thread; never blocks on the network) ---------------

    def submit(self, frame: Any, at: float | None = None) -> None:
        """Offer the latest frame, to go out at time ``at`` (on the sink's
        clock; None: at once); a frame still waiting is dropped (counted)."""
        with self._cond:
            self._n["submitted"] += 1
            if self._has_frame:
                self._n["dropped"] += 1
            self._slot, self._slot_at, self._has_frame = frame, at, True
            self._cond.notify()

    def post(self, datagram: bytes, at: float | None = None) -> None:
        """Queue one event datagram, to go out at time ``at`` (on the sink's
        clock; None: at once). Events are sent in time order; they are never
        replaced by newer ones, only refused (counted) beyond ``max_events``."""
        with self._cond:
            if len(self._events) >= self._max_events:
                self._n["events_dropped"] += 1
                return
            heapq.heappush(self._events, (-math.inf if at is None else at,
                                          next(self._event_seq), datagram))
            self._cond.notify()

    def stats(self) -> SinkStats:
        with self._cond:
            late = np.asarray(self._late, dtype=float)
            n = dict(self._n)
        tail = {"late_p99_ms": float(np.percentile(late, 99) * 1e3),
                "late_max_ms": float(late.max() * 1e3)} if late.size else {}
        return SinkStats(name=self.name, **n, **tail)

    # --- the sender thread ------------------------------------------------------

    def _run(self) -> None:
        held: list[bytes] | None = None   # an encoded frame waiting for its due time
        held_at = -math.inf
        while True:
            with self._cond:
                while not self._stop and not (self._has_frame and held is None):
                    due = min(held_at if held is not None else math.inf,
                              self._events[0][0] if self._events else math.inf)
                    wait = due - self._now()
                    if wait <= 0:
                        break
                    self._cond.wait(None if wait == math.inf else wait)
                now = self._now()
                events = []
                while self._events and self._events[0][0] <= now:
                    events.append(heapq.heappop(self._events)[2])
                if self._stop and self._events:   # cues for music never shown: dropped
                    self._n["events_dropped"] += len(self._events)
                    self._events.clear()
                frame = at = None
                take = held is None and self._has_frame
                if take:
                    frame, at = self._slot, self._slot_at
                    self._slot, self._slot_at, self._has_frame = None, None, False
                stopping = self._stop
            sent_events = sum(bool(self._send(d)) for d in events)
            if take:
                held, held_at = self._encode_frame(frame), -math.inf if at is None else at
            if held is not None and (stopping or held_at <= self._now()):
                self._send_frame(held, held_at)
                held = None
            with self._cond:
                self._n["events_sent"] += sent_events
                done = stopping and not self._has_frame   # one behind the held frame goes out too
            if done:
                return

    def _encode_frame(self, frame: Any) -> list[bytes] | None:
        try:
            return list(self._encode(frame))
        except Exception as err:  # noqa: BLE001 - a bad frame must not kill the sink
            self._count("errors", f"cannot encode a frame: {err}")
            return None

    def _send_frame(self, datagrams: list[bytes], at: float) -> None:
        if at > -math.inf:
            late = self._now() - at
            with self._cond:
                self._late.append(late)
        for datagram in datagrams:
            outcome = self._send(datagram)
            if outcome is None:  # send buffer full: the rest of this frame is stale anyway
                return
        with self._cond:
            self._n["sent"] += 1

    def _send(self, datagram: bytes) -> bool | None:
        """True if sent, False if refused or failed, None if the buffer is full."""
        sock = self._sock
        if sock is None:
            return False
        try:
            sock.send(datagram)
        except (BlockingIOError, InterruptedError):
            self._count("would_block")
            return None
        except ConnectionRefusedError:
            self._count("refused", f"no receiver at {self.host}:{self.port} (port unreachable)")
            return False
        except OSError as err:
            self._count("errors", f"send failed: {err.strerror or err}")
            return False
        with self._cond:
            self._n["datagrams"] += 1
            self._n["bytes"] += len(datagram)
        return True

    def _count(self, key: str, note: str | None = None) -> None:
        with self._cond:
            self._n[key] += 1
        if note and key not in self._logged:  # log the first of each kind only
            self._logged.add(key)
            log.warning("%s: %s", self.name, note)


class VmcSink(UdpSink):
    """VMC frames of one rig to a Marionette (default 127.0.0.1:39539)."""

    def __init__(self, rig: Any, host: str = "127.0.0.1", port: int = 39539, bundled: bool = True,
                 bundle_limit: int = DEFAULT_BUNDLE_LIMIT, status_interval_s: float = 1.0) -> None:
        self.encoder = VmcEncoder(rig, bundled, bundle_limit, status_interval_s)
        super().__init__(host, port, self._encode_item, name="vmc")

    def _encode_item(self, item: tuple[Any, float]) -> list[bytes]:
        return self.encoder.encode(*item)

    def submit(self, pose: Any, t: float, at: float | None = None) -> None:  # type: ignore[override]
        """Offer the pose to show at ``at`` (None: now); ``t`` is the performer's time in seconds."""
        super().submit((pose, t), at)


class OscSink(UdpSink):
    """The plain OSC scheme (live.output.osc_plain) for VJ tools: frames and events."""

    def __init__(self, joints: Sequence[str], host: str = "127.0.0.1", port: int = 7000,
                 prefix: str = "/live", rotation: str = "both", bundle: bool = False,
                 bundle_limit: int = DEFAULT_BUNDLE_LIMIT) -> None:
        self.encoder = PlainOscEncoder(joints, prefix, rotation, bundle, bundle_limit)
        super().__init__(host, port, self._encode_item, name="osc")

    def _encode_item(self, item: tuple[Any, dict[str, Any] | None]) -> list[bytes]:
        return self.encoder.encode_pose(*item)

    def submit(self, pose: Any, positions: dict[str, Any] | None = None,  # type: ignore[override]
               at: float | None = None) -> None:
        super().submit((pose, positions), at)

    def note(self, pitch: int, velocity: int, duration_s: float, at: float | None = None) -> None:
        self.post(self.encoder.note(pitch, velocity, duration_s), at)

    def beat(self, count: int, at: float | None = None) -> None:
        self.post(self.encoder.beat(count), at)

    def segment(self, index: int, n_notes: int, duration_s: float, at: float | None = None) -> None:
        self.post(self.encoder.segment(index, n_notes, duration_s), at)

    def tempo(self, bpm: float, at: float | None = None) -> None:
        self.post(self.encoder.tempo(bpm), at)


# --- MIDI thru ----------------------------------------------------------------

_RELEASE = object()   # a mark on the thru heap: release what sounds (MidiThru.release)


@dataclass(frozen=True, slots=True)
class ThruStats:
    """Counters of a MidiThru; lateness is send time minus deadline."""

    submitted: int
    sent: int
    pending: int
    discarded: int
    late_max_s: float


class MidiThru:
    """Forward MIDI to ``send`` (an output port's ``send``) ``delay_s`` after
    each message's arrival stamp, on a monotonic schedule."""

    def __init__(self, send: Callable[[mido.Message], Any], delay_s: float,
                 now: Callable[[], float] = time.perf_counter,
                 min_gap_s: float = DEFAULT_MIN_GAP_S, max_pending: int = 100_000) -> None:
        if delay_s < 0:
            raise ValueError("delay_s must not be negative")
        self._send_fn = send
        self.delay_s = float(delay_s)  # may be changed live; applies to new messages
        self._now = now
        self.min_gap_s = min_gap_s
        self._max_pending = max_pending
        self._heap: list[tuple[float, int, mido.Message]] = []
        self._seq = itertools.count()
        self._cond = threading.Condition()
        self._stop = False
        self._thread: threading.Thread | None = None
        self._sounding: set[tuple[int, int]] = set()
        self._channels: set[int] = set()
        self._n = {"submitted": 0, "sent": 0, "discarded": 0}
        self._late_max = 0.0

    def start(self) -> MidiThru:
        if self._thread is None:
            self._stop = False
            self._thread = threading.Thread(target=self._run, name="sink-thru", daemon=True)
            self._thread.start()
        return self

    def submit(self, message: mido.Message, stamp: float | None = None) -> None:
        """Schedule ``message`` for ``stamp + delay_s`` (stamp: perf_counter
        arrival time, default now). Accepts a ``StampedMessage`` as well."""
        if stamp is None and hasattr(message, "message") and hasattr(message, "time"):
            message, stamp = message.message, message.time  # a live.midi.ports.StampedMessage
        at = (self._now() if stamp is None else stamp) + self.delay_s
        with self._cond:
            self._n["submitted"] += 1
            if len(self._heap) >= self._max_pending:
                self._n["discarded"] += 1
                return
            heapq.heappush(self._heap, (at, next(self._seq), message))
            self._cond.notify()

    def _run(self) -> None:
        last_sent = -float("inf")
        while True:
            with self._cond:
                while not self._stop:
                    if self._heap:
                        wait = max(self._heap[0][0], last_sent + self.min_gap_s) - self._now()
                        if wait <= 0:
                            break
                        self._cond.wait(wait)
                    else:
                        self._cond.wait()
                if self._stop:
                    return
                deadline, _, message = heapq.heappop(self._heap)
            if message is _RELEASE:
                self._release_sounding()
                last_sent = self._now()
                continue
            try:
                self._send_fn(message)
            except Exception as err:  # noqa: BLE001 - a port error must not kill the thread
                log.warning("MIDI thru: send failed: %s", err)
            last_sent = self._now()
            self._track(message)
            with self._cond:
                self._n["sent"] += 1
                self._late_max = max(self._late_max, last_sent - deadline)

    def _track(self, message: mido.Message) -> None:
        kind = message.type
        if kind == "note_on" and message.velocity > 0:
            self._sounding.add((message.channel, message.note))
            self._channels.add(message.channel)
        elif kind in ("note_off", "note_on"):
            self._sounding.discard((message.channel, message.note))

    def close(self, timeout: float = 2.0) -> None:
        """Stop, join, discard what is pending, and release sounding notes."""
        if not _stop_thread(self, timeout):
            return
        with self._cond:
            self._n["discarded"] += len(self._heap)
            self._heap.clear()
        self._release_sounding()

    def release(self, stamp: float) -> None:
        """Once what arrived before ``stamp`` has gone out (``stamp + delay_s``),
        end every note left sounding: the input went away, and with it the
        note-offs still to come (a pulled cable must not leave the synth on)."""
        with self._cond:
            heapq.heappush(self._heap, (stamp + self.delay_s, next(self._seq), _RELEASE))
            self._cond.notify()

    def _release_sounding(self) -> None:
        for message in release_messages(self._sounding, self._channels, clock=False):
            try:
                self._send_fn(message)
            except Exception as err:  # noqa: BLE001
                log.warning("MIDI thru: release failed: %s", err)
                break
            time.sleep(self.min_gap_s)
        self._sounding.clear()

    def reset(self) -> list[mido.Message]:
        """Drop what is pending and forget what sounds, for an output about to be
        replaced; return the messages that release what sounded there."""
        with self._cond:
            self._n["discarded"] += len(self._heap)
            self._heap.clear()
            sounding, channels = set(self._sounding), set(self._channels)
            self._sounding.clear()
        return release_messages(sounding, channels, clock=False)

    def stats(self) -> ThruStats:
        with self._cond:
            return ThruStats(pending=len(self._heap), late_max_s=self._late_max, **self._n)

    def __enter__(self) -> MidiThru:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
