"""Pure figures of ``bench live`` from stamped datagrams and sent messages; no I/O.

    vmc_frame_times(datagrams) -> arrival of each frame (its Blend/Apply datagram)
    grid_lateness(streams, fps) -> each frame's arrival after its ideal deadline
    interval_jitter(times, fps) -> intervals minus the period
    note_events(datagrams, prefix) -> (arrival, pitch) of each /live/note
    melody_onsets(sent, channel, chord_window_s, final_wait_s) -> what the tracker will see
    match_notes(onsets, events, lookahead_s) -> added latency of each matched note
    latency_figures(sent, osc, channel, lookahead_s, fps, origin, margin_s) -> the summary
"""
from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from live.bench.stats import summary

APPLY = b"/VMC/Ext/Blend/Apply\x00"


def vmc_frame_times(datagrams: Iterable[tuple[float, bytes]]) -> np.ndarray:
    """A frame is complete when its datagram holding ``/VMC/Ext/Blend/Apply``
    arrives (what a receiver waits for); the times of those datagrams."""
    return np.array([t for t, data in datagrams if APPLY in data], dtype=float)


def grid_lateness(streams: Sequence[np.ndarray], fps: float) -> tuple[float, list[np.ndarray]]:
    """How late each frame arrived after its place on the ideal grid ``t0 + k/fps``;
    and the grid's origin ``t0`` (plus the least transport time), so that a
    frame's slot deadline is ``origin + k / fps``.

    The grid's origin is not visible from outside, so it is the earliest
    arrival's phase: lateness is measured against the most punctual frame
    (the fixed cost of a send over loopback drops out). Every stream (one per
    avatar, all driven by one clock) shares the origin, so a later avatar's
    wait for the ones before it counts.

    A frame's grid slot is first the one its arrival falls in (relative to
    the median phase, a quarter of a period early allowed), then, walking
    back from the last frame, at most the slot before the next frame's: frames
    go out in order, so a frame late by most of a period, followed by an
    on-time one, keeps its own slot instead of taking the next. A frame more
    than a whole period late (the clock then skips a deadline) is ambiguous
    from arrival times alone; the clock's own count of late frames has it."""
    period = 1.0 / fps
    times = [np.asarray(s, dtype=float) for s in streams]
    if not any(s.size for s in times):
        return float("nan"), [np.array([]) for _ in times]
    pooled = np.concatenate([s for s in times if s.size])
    first = pooled.min()
    phase = pooled - period * np.round((pooled - first) / period)
    ref = float(np.median(phase))
    slotted = []
    for s in times:
        k = np.floor((s - ref) / period + 0.25)
        for i in range(k.size - 2, -1, -1):
            k[i] = min(k[i], k[i + 1] - 1)
        slotted.append(s - ref - k * period)
    base = min(float(c.min()) for c in slotted if c.size)
    return ref + base, [c - base for c in slotted]


def interval_jitter(times: np.ndarray, fps: float) -> np.ndarray:
    """Frame intervals at the receiver minus the period (a skipped frame shows
    as one period more)."""
    t = np.asarray(times, dtype=float)
    return np.diff(t) - 1.0 / fps


def note_events(datagrams: Iterable[tuple[float, bytes]], prefix: str = "/live") -> list[tuple[float, int]]:
    """(arrival, pitch) of every ``PREFIX/note pitch velocity duration`` message
    (sent as plain messages, never inside a bundle)."""
    address = (prefix + "/note").encode() + b"\x00"
    head = address + b"\x00" * (-len(address) % 4) + b",iif\x00\x00\x00\x00"
    out = []
    for t, data in datagrams:
        if data.startswith(head):
            (pitch,) = struct.unpack_from(">i", data, len(head))
            out.append((t, pitch))
    return out


@dataclass(frozen=True, slots=True)
class Onset:
    """A melody note as the daemon's tracker forms it, in the sender's times:
    ``sent`` its first note-on (a chord keeps the first), ``pitch`` the top
    note, ``final`` when the tracker can hand it over (it has ended and the
    beat window after its onset has passed)."""

    sent: float
    pitch: int
    final: float


def melody_onsets(sent: Sequence[tuple[float, Any]], channel: int,
                  chord_window_s: float = 0.02, final_wait_s: float = 0.04) -> list[Onset]:
    """The melody notes of ``(send time, mido message)`` pairs on ``channel``,
    grouped as ``live.midi.notes.NoteTracker`` groups them (skyline chords; a note
    ends at its note-off or at the next onset)."""
    out: list[Onset] = []
    cur: tuple[float, int] | None = None        # (onset, pitch)

    def close(note: tuple[float, int], ended: float) -> None:
        out.append(Onset(note[0], note[1], max(ended, note[0] + final_wait_s)))

    for t, msg in sent:
        kind = getattr(msg, "type", "")
        if kind not in ("note_on", "note_off") or msg.channel != channel:
            continue
        if kind == "note_on" and msg.velocity > 0:
            if cur is not None:
                if t - cur[0] <= chord_window_s:
                    cur = (cur[0], max(cur[1], msg.note))
                    continue
                close(cur, t)
            cur = (t, msg.note)
        elif cur is not None and msg.note == cur[1]:
            close(cur, t)
            cur = None
    return out


@dataclass(frozen=True, slots=True)
class NoteLatency:
    sent: float
    pitch: int
    arrival: float
    added_s: float          # arrival - send - look-ahead
    held_s: float           # how long the note took to become final, from its onset

    def split(self, origin: float, fps: float, lookahead_s: float) -> tuple[float, float]:
        """(before, after) the deadline of the frame the event went out with,
        on the grid ``origin + k / fps``: ``before`` is the MIDI transport to the
        daemon plus the wait for that frame (so ``before - 1/fps`` is a lower
        bound of the transport alone), ``after`` the output path."""
        period = 1.0 / fps
        # a tenth of a period of slack: the event datagram can beat the
        # quickest VMC frame (the origin) by a little
        deadline = origin + period * np.floor((self.arrival - origin) / period + 0.1)
        return deadline - self.sent - lookahead_s, self.arrival - deadline


def match_notes(onsets: Sequence[Onset], events: Sequence[tuple[float, int]],
                lookahead_s: float, search_s: float = 30.0) -> tuple[list[NoteLatency], int]:
    """Pair each received note event with the next unmatched sent onset of the
    same pitch (both are in onset order); (matches, events left unmatched)."""
    out: list[NoteLatency] = []
    unmatched = 0
    j = 0
    for arrival, pitch in events:
        due = arrival - lookahead_s
        k = j
        while k < len(onsets) and not (onsets[k].pitch == pitch and abs(onsets[k].sent - due) < search_s):
            k += 1
        if k == len(onsets):
            unmatched += 1
            continue
        o = onsets[k]
        out.append(NoteLatency(o.sent, o.pitch, arrival, arrival - o.sent - lookahead_s,
                               o.final - o.sent))
        j = k + 1
    return out, unmatched


def latency_figures(sent: Sequence[tuple[float, Any]], osc: Iterable[tuple[float, bytes]],
                    channel: int, lookahead_s: float, fps: float, origin: float,
                    margin_s: float) -> dict:
    """Added latency of the melody notes ``sent`` whose ``/live/note`` came
    back in ``osc``, in ms. Split by whether a note could be on time: the
    tracker hands a note over only once it has ended, so one held longer than
    the look-ahead (less the planner's ``margin_s``) is late by design."""
    matched, unmatched = match_notes(melody_onsets(sent, channel), note_events(osc), lookahead_s)
    cut = lookahead_s - margin_s - 0.01
    on_time = [m for m in matched if m.held_s <= cut]
    held = [m.added_s * 1e3 for m in matched if m.held_s > cut]
    added = [m.added_s * 1e3 for m in on_time]
    parts = np.array([m.split(origin, fps, lookahead_s) for m in on_time]).reshape(-1, 2) * 1e3
    s = summary(added)
    frame_ms = 1e3 / fps
    return {"notes": len(matched), "unmatched_events": unmatched, "added_ms": s,
            "min_ms": float(min(added)) if added else float("nan"),
            "before_frame_ms": summary(parts[:, 0]), "after_frame_ms": summary(parts[:, 1]),
            "midi_transport_at_least_ms":
                float(max(0.0, parts[:, 0].max() - frame_ms)) if parts.size else float("nan"),
            "frame_ms": frame_ms, "within_one_frame": bool(added) and s["max"] <= frame_ms,
            "held_longer_than_lookahead": {"notes": len(held), "added_ms": summary(held)}}
