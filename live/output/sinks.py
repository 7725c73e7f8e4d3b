"""Output sinks of the live daemon: UDP (VMC, plain OSC) and MIDI thru.

Each implements ``live.output.sink.Sink``, owns one thread and has the same
lifecycle::

    with VmcSink(rig, "127.0.0.1", 39539) as vmc:     # start() ... close()
        vmc.submit(Frame(pose, t, render_s), at)       # never blocks, never raises on the network
        vmc.post(NoteCue(60, 90, 0.5), at)             # VMC has no cues: ignored
        vmc.stats()                                    # -> UdpStats

A UDP sink keeps a one-slot mailbox: :meth:`UdpSink.submit` replaces the
frame waiting there (the stale one is dropped and counted), so a slow or
absent receiver never delays the frame clock or another sink. A frame is
encoded when submitted, in the caller's thread (the frame clock's, ahead of
the deadline), and waits in the mailbox for its due time ``at``, so frames
computed ahead leave on the grid however many avatars there are. The sink's
thread wakes only when something falls due: it sleeps until the next frame
of the grid its frames arrive on, and a submit wakes it only when that frame
is due sooner. One wake-up per frame, not one per submit plus one per send:
each costs 35-70 us of CPU on a virtual machine (docs/DESIGN.md §7). The
daemon's frame thread goes further: it encodes each sink's frame
(:meth:`UdpSink.prepare`) and sends it on the deadline itself
(:meth:`UdpSink.deliver`), so the sinks' threads wake only for cues.
Cues (notes, beats) are encoded when posted and go
through a bounded queue beside the mailbox, in time order
(:meth:`UdpSink.post`); they are never replaced by newer ones. The socket is
a connected, non-blocking UDP socket: a full send buffer (``EAGAIN``) drops
the rest of that frame, and the ICMP "port unreachable" that comes back when
nobody listens (``ECONNREFUSED`` on a later send) is counted, never raised.

:class:`MidiThru` forwards the messages of :class:`MidiCue` to a MIDI output
at their due times (the daemon posts each at its arrival stamp plus the
look-ahead), on a heap of absolute deadlines served by its thread; sends are
spaced by ``min_gap_s`` (JACK drops bursts), and closing releases every note
it left sounding.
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
from typing import Any

import mido
import numpy as np

from live.errors import PortError
from live.midi.file_player import DEFAULT_MIN_GAP_S, release_messages
from live.output.blend import FaceLayout, face_messages, with_face
from live.output.osc import DEFAULT_BUNDLE_LIMIT
from live.output.osc_plain import PlainOscEncoder
from live.output.sink import Cue, Frame, MidiCue, ThruStats, UdpStats
from live.output.vmc import VmcEncoder

log = logging.getLogger(__name__)

# A frame or cue due this little before the sender wakes anyway waits for that
# wake-up (the grid's due times differ from the one it expects by rounding)
GRID_SLACK_S = 0.0002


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
    """A UDP sender with its own thread, a latest-frame mailbox and an event queue.

    ``encode(frame) -> datagrams`` turns what :meth:`submit` was given into
    datagrams, in the sink's thread; ``encode_cue(cue) -> datagram`` a cue,
    when posted (None: not one for this sink, ignored)."""

    def __init__(self, host: str, port: int, encode: Callable[[Frame], Sequence[bytes]],
                 encode_cue: Callable[[Cue], bytes | None] = lambda cue: None,
                 name: str = "udp", max_events: int = 4096,
                 now: Callable[[], float] = time.perf_counter) -> None:
        self.host, self.port, self.name = host, int(port), name
        self._encode = encode
        self._encode_cue = encode_cue
        self._cond = threading.Condition()
        self._slot: list[bytes] | None = None     # the latest frame's datagrams
        self._slot_at = -math.inf                  # when they are due (-inf: at once)
        self._has_frame = False
        # when the sender wakes by itself (-inf while it is awake): a submit due
        # no sooner need not wake it
        self._wakes_at = -math.inf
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

    def submit(self, frame: Frame, at: float | None = None) -> None:
        """Offer the latest frame, to go out at time ``at`` (on the sink's
        clock; None: at once); a frame still waiting is dropped (counted).
        It is encoded here, in the caller's thread; one that cannot be is
        counted as an error and leaves the mailbox as it was."""
        datagrams = self._encode_frame(frame)
        due = -math.inf if at is None else at
        with self._cond:
            self._n["submitted"] += 1
            if datagrams is None:
                return
            if self._has_frame:
                self._n["dropped"] += 1
            self._slot, self._slot_at, self._has_frame = datagrams, due, True
            if due < self._wakes_at - GRID_SLACK_S:
                self._cond.notify()

    def prepare(self, frame: Frame) -> list[bytes] | None:
        """A frame's datagrams, for :meth:`deliver`; None if it cannot be
        encoded (counted as an error)."""
        return self._encode_frame(frame)

    def deliver(self, datagrams: list[bytes] | None, at: float) -> None:
        """Send a prepared frame due at ``at`` now, in the caller's thread:
        the daemon's frame thread sends every sink's frame on its deadline
        itself, so no sink thread wakes for frames (each wake-up costs CPU).
        Never blocks on the network."""
        with self._cond:
            self._n["submitted"] += 1
        if datagrams is not None:
            self._send_frame(datagrams, at)

    def post(self, cue: Cue, at: float | None = None) -> None:
        """Queue a cue's datagram, to go out at time ``at`` (on the sink's
        clock; None: at once). Events are sent in time order; they are never
        replaced by newer ones, only refused (counted) beyond ``max_events``."""
        datagram = self._encode_cue(cue)
        if datagram is None:
            return
        with self._cond:
            if len(self._events) >= self._max_events:
                self._n["events_dropped"] += 1
                return
            due = -math.inf if at is None else at
            heapq.heappush(self._events, (due, next(self._event_seq), datagram))
            if due < self._wakes_at - GRID_SLACK_S:
                self._cond.notify()

    def stats(self) -> UdpStats:
        with self._cond:
            recent = list(self._late)   # the sums outside the lock: the sender takes it per frame
            n = dict(self._n)
        if not recent:
            return UdpStats(name=self.name, **n)
        late = np.asarray(recent, dtype=float)
        return UdpStats(name=self.name, **n, late_p99_ms=float(np.percentile(late, 99) * 1e3),
                        late_max_ms=float(late.max() * 1e3))

    # --- the sender thread ------------------------------------------------------

    def _run(self) -> None:
        # The next frame is expected one interval after the last, the interval
        # its due times have kept: the sender sleeps until then and a frame due
        # on that grid goes out on that one wake-up. Off the grid (the first
        # frame, one skipped) a submit wakes it.
        expected = math.inf
        last_at = interval = math.nan
        while True:
            with self._cond:
                while not self._stop:
                    due = min(self._slot_at if self._has_frame else expected,
                              self._events[0][0] if self._events else math.inf)
                    wait = due - self._now()
                    if wait <= 0:
                        break
                    self._wakes_at = due
                    self._cond.wait(None if wait == math.inf else wait)
                self._wakes_at = -math.inf
                now = self._now()
                events = []
                while self._events and self._events[0][0] <= now:
                    events.append(heapq.heappop(self._events)[2])
                stopping = self._stop
                if stopping and self._events:   # cues for music never shown: dropped
                    self._n["events_dropped"] += len(self._events)
                    self._events.clear()
                frame, at = None, -math.inf
                if self._has_frame and (stopping or self._slot_at <= now):
                    frame, at = self._slot, self._slot_at
                    self._slot, self._slot_at, self._has_frame = None, -math.inf, False
                elif not self._has_frame and expected <= now:
                    expected = math.inf          # the expected frame did not come
            sent_events = sum(bool(self._send(d)) for d in events)
            if frame is not None:
                self._send_frame(frame, at)
                if at > -math.inf:
                    interval, last_at = at - last_at, at
                    expected = at + interval if interval > 0 else math.inf
            with self._cond:
                self._n["events_sent"] += sent_events
                done = stopping and not self._has_frame
            if done:
                return

    def _encode_frame(self, frame: Frame) -> list[bytes] | None:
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
    """VMC frames of one rig to a Marionette (default 127.0.0.1:39539); ``t``
    of each frame is its /VMC/Ext/T. A frame's face (eyes, breath,
    blendshapes: live.output.blend) goes before its Blend/Apply, names as
    ``blendshapes`` says. VMC has no cues: posted ones are ignored."""

    def __init__(self, rig: Any, host: str = "127.0.0.1", port: int = 39539, bundled: bool = True,
                 bundle_limit: int = DEFAULT_BUNDLE_LIMIT, status_interval_s: float = 1.0,
                 blendshapes: str = "vrm0", look_blendshapes: bool = False) -> None:
        self.encoder = VmcEncoder(rig, bundled, bundle_limit, status_interval_s)
        self.face = FaceLayout.for_rig(rig, blendshapes, look_blendshapes)
        super().__init__(host, port, self._encode_item, name="vmc")

    def _encode_item(self, frame: Frame) -> list[bytes]:
        datagrams = self.encoder.encode(frame.pose, frame.t)
        if frame.face is None:
            return datagrams
        return with_face(datagrams, face_messages(self.face, frame.face, frame.pose.rotations),
                         self.encoder.bundled, self.encoder.bundle_limit)


class OscSink(UdpSink):
    """The plain OSC scheme (live.output.osc_plain) for VJ tools: frames and cues."""

    def __init__(self, joints: Sequence[str], host: str = "127.0.0.1", port: int = 7000,
                 prefix: str = "/live", rotation: str = "both", bundle: bool = False,
                 bundle_limit: int = DEFAULT_BUNDLE_LIMIT) -> None:
        self.encoder = PlainOscEncoder(joints, prefix, rotation, bundle, bundle_limit)
        super().__init__(host, port, self._encode_item, self.encoder.encode_cue, name="osc")

    def _encode_item(self, frame: Frame) -> list[bytes]:
        datagrams = self.encoder.encode_pose(frame.pose)
        if frame.face is not None:
            datagrams.append(self.encoder.encode_face(frame.face))
        return datagrams


# --- MIDI thru ----------------------------------------------------------------

_RELEASE = object()   # a mark on the thru heap: release what sounds (MidiThru.release)


class MidiThru:
    """Forward the messages of MIDI cues to ``send`` (an output port's
    ``send``) at their due times, on a monotonic schedule. A MIDI output shows
    no frames: submitted ones are ignored."""

    name = "thru"

    def __init__(self, send: Callable[[mido.Message], Any],
                 now: Callable[[], float] = time.perf_counter,
                 min_gap_s: float = DEFAULT_MIN_GAP_S, max_pending: int = 100_000) -> None:
        self._send_fn = send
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

    def submit(self, frame: Frame, at: float | None = None) -> None:
        """Frames have nothing to forward."""

    def post(self, cue: Cue, at: float | None = None) -> None:
        """Schedule a MIDI cue's message for ``at`` (perf_counter; None: now);
        other cues are not MIDI and are ignored."""
        if not isinstance(cue, MidiCue):
            return
        message = cue.message
        at = self._now() if at is None else at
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

    def release(self, at: float) -> None:
        """Once what is due before ``at`` has gone out, end every note left
        sounding: the input went away, and with it the note-offs still to come
        (a pulled cable must not leave the synth on)."""
        with self._cond:
            heapq.heappush(self._heap, (at, next(self._seq), _RELEASE))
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
            return ThruStats(name=self.name, pending=len(self._heap), late_max_s=self._late_max,
                             **self._n)

    def __enter__(self) -> MidiThru:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
