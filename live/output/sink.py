"""The one interface every output implements, and the records that cross it.

A performer's frame loop hands each of its sinks the same :class:`Frame` with
the deadline it is due at, and each musical moment as a :class:`Cue` with its
due time; a sink takes what concerns it and ignores the rest (VMC shows frames
and no cues, MIDI thru forwards only :class:`MidiCue`, plain OSC sends both).
Times are on the sink's clock (``time.perf_counter`` in the daemon); ``None``
means at once. Neither call blocks on the network or raises on it.

    sink.submit(frame, at)     the latest frame, due at ``at``
    sink.post(cue, at)         a musical event, due at ``at``
    sink.stats()               its counters, a frozen record
    sink.close()               sends what is due, stops its thread
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import mido

from live.body.rig import Pose
from live.motion.face import Face


@dataclass(frozen=True, slots=True)
class Frame:
    """One performer's pose for one frame."""

    pose: Pose
    t: float            # seconds since the stream started (/VMC/Ext/T), never negative
    render_s: float     # the render clock's time of the pose (what the window shows)
    face: Face | None = None   # eyes, blendshapes and breath (live/motion/face.py); None: none sent


# --- musical cues ---------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class NoteCue:
    pitch: int
    velocity: int
    duration_s: float


@dataclass(frozen=True, slots=True)
class BeatCue:
    count: int           # a running counter per performer: a change is a trigger


@dataclass(frozen=True, slots=True)
class SegmentCue:
    index: int
    n_notes: int
    duration_s: float


@dataclass(frozen=True, slots=True)
class TempoCue:
    bpm: float


@dataclass(frozen=True, slots=True)
class MidiCue:
    """An input message, forwarded as it came (MIDI thru)."""

    message: mido.Message


Cue = NoteCue | BeatCue | SegmentCue | TempoCue | MidiCue


# --- counters --------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class UdpStats:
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


@dataclass(frozen=True, slots=True)
class ThruStats:
    """Counters of a MidiThru; lateness is send time minus due time."""

    name: str
    submitted: int
    sent: int
    pending: int
    discarded: int
    late_max_s: float


@dataclass(frozen=True, slots=True)
class FeedStats:
    """Counters of an in-process frame feed (the window's)."""

    name: str
    submitted: int


@dataclass(frozen=True, slots=True)
class WebStats:
    """Counters of the web server (one record for every performer's sink):
    ``dropped`` frames were replaced before a client's turn came (slow
    client), ``refused`` connections came beyond ``max_clients``."""

    name: str
    submitted: int
    clients: int
    connections: int
    refused: int
    sent: int
    dropped: int
    requests: int
    not_found: int


SinkStats = UdpStats | ThruStats | FeedStats | WebStats


class Sink(Protocol):
    """What the daemon knows of an output."""

    @property
    def name(self) -> str: ...

    def submit(self, frame: Frame, at: float | None = None) -> None: ...

    def post(self, cue: Cue, at: float | None = None) -> None: ...

    def stats(self) -> SinkStats: ...

    def close(self) -> None: ...


__all__ = ["BeatCue", "Cue", "FeedStats", "Frame", "MidiCue", "NoteCue", "SegmentCue", "Sink",
           "SinkStats", "TempoCue", "ThruStats", "UdpStats", "WebStats"]
