"""Play a MIDI file into a port as a sequencer does: the pure schedule, and a
runner paced by absolute deadlines on a monotonic clock.

API::

    schedule(midi_data, speed=1.0, clock=True, min_gap_s=thru.min_gap_s) -> tuple[(time_s, Message), ...]
    play(events, send, now=time.perf_counter, stop=None, lead_s=0.0, sleep=time.sleep) -> PlayReport
    release_messages(sounding, clock) -> list[Message]    what a stop sends

``schedule`` is pure: the file's channel messages (meta events dropped) at
their tempo-mapped times divided by ``speed``; with ``clock``, a MIDI Start at
0, a Timing Clock every 1/24 beat of the tempo map (ticks, so tempo changes
move it) up to the end of the file, and a Stop at the end. At equal times
Start comes first, then Clock, then the file's messages in file order (note
offs before note-ons), Stop last. Messages closer than ``min_gap_s`` are
pushed apart: JACK drops bursts sent back to back (~300 of 1000 arrive), 0.2 ms
apart loses nothing. A chord of ten notes is thus spread over 2 ms.

``play`` sends each message at ``t0 + time`` with ``t0 = now() + lead_s``:
it waits for each absolute deadline, so sleep overshoot never accumulates
and a late message is sent at once, yet never sooner than ``min_gap_s``
after the one before (after a stall it catches up paced, not in a burst). A set ``stop`` event or Ctrl-C ends it
early; either way it then releases what sounds: a note-off for every
sounding note, sustain off and All Notes Off on each channel it used, and
Stop when a clock ran.
"""
from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import mido

from live.config.schema import Float
from live.config.sections import ThruSection

DEFAULT_MIN_GAP_S = ThruSection().min_gap_s
CLOCKS_PER_BEAT = 24
# Tempo factors a file may play at (replay --speed, run FILE --speed): a
# command-line value with no config key, so its bounds are stated here, once.
SPEED = Float(0.05, 20.0)
MIN_SPEED, MAX_SPEED = SPEED.lo, SPEED.hi

_START = mido.Message("start")
_STOP = mido.Message("stop")
_CLOCK = mido.Message("clock")

# Order at equal times (tables over if-chains).
_RANK_START, _RANK_CLOCK, _RANK_FILE, _RANK_STOP = 0, 1, 2, 3


def schedule(
    midi_data: Any,
    speed: float = 1.0,
    clock: bool = True,
    min_gap_s: float = DEFAULT_MIN_GAP_S,
) -> tuple[tuple[float, mido.Message], ...]:
    """(seconds from the start, message) pairs for playing ``midi_data`` (a
    ``live.midi.smf.MidiData``) at ``speed`` times its tempo."""
    check_speed(speed)
    items: list[tuple[float, int, int, mido.Message]] = []
    seq = 0
    end_s = float(midi_data.duration_s)
    for event in midi_data.events:
        message = event.message
        if isinstance(message, mido.MetaMessage) or message.is_realtime:
            continue
        items.append((float(event.time_s), _RANK_FILE, seq, message))
        seq += 1
        end_s = max(end_s, float(event.time_s))
    if clock:
        items.append((0.0, _RANK_START, -1, _START))
        ticks_per_clock = midi_data.ticks_per_beat / CLOCKS_PER_BEAT
        k = 0
        while True:
            t = float(midi_data.seconds_at(k * ticks_per_clock))
            if t >= end_s and k > 0:
                break
            items.append((t, _RANK_CLOCK, k, _CLOCK))
            k += 1
        items.append((end_s, _RANK_STOP, 0, _STOP))
    items.sort(key=lambda item: item[:3])
    out: list[tuple[float, mido.Message]] = []
    last = -float("inf")
    for t, _, _, message in items:
        at = max(t / speed, last + min_gap_s)
        out.append((at, message))
        last = at
    return tuple(out)


def check_speed(speed: Any) -> float:
    """``speed`` as a float, or ValueError naming the bounds."""
    try:
        return SPEED.check(speed)
    except (TypeError, ValueError) as err:
        raise ValueError(f"speed {speed!r}: must be {err}") from None


@dataclass(frozen=True, slots=True)
class PlayReport:
    """What a run of :func:`play` did; lateness is send time minus deadline."""

    sent: int
    total: int
    interrupted: bool
    t0: float
    elapsed_s: float
    late_median_s: float
    late_max_s: float


def release_messages(sounding: Iterable[tuple[int, int]], channels: Iterable[int],
                     clock: bool) -> list[mido.Message]:
    """Note-offs for the sounding (channel, note) pairs, then sustain off and
    All Notes Off (CC 64 = 0, CC 123) on each channel, then Stop if a clock ran."""
    out = [mido.Message("note_off", channel=c, note=n, velocity=0) for c, n in sorted(sounding)]
    for c in sorted(set(channels)):
        out.append(mido.Message("control_change", channel=c, control=64, value=0))
        out.append(mido.Message("control_change", channel=c, control=123, value=0))
    if clock:
        out.append(_STOP)
    return out


def play(
    events: Sequence[tuple[float, mido.Message]],
    send: Callable[[mido.Message], Any],
    now: Callable[[], float] = time.perf_counter,
    stop: threading.Event | None = None,
    lead_s: float = 0.0,
    min_gap_s: float = DEFAULT_MIN_GAP_S,
    sleep: Callable[[float], Any] = time.sleep,
) -> PlayReport:
    """Send ``events`` (from :func:`schedule`) through ``send`` on time.

    ``now`` and ``sleep`` are injected (tests pass a fake clock); with a
    ``stop`` event the waits are ``stop.wait`` so setting it ends at once."""
    sounding: set[tuple[int, int]] = set()
    channels: set[int] = set()
    clock_running = False
    lateness: list[float] = []
    interrupted = False
    sent = 0
    t0 = now() + lead_s
    last_sent = -float("inf")
    try:
        for t, message in events:
            deadline = t0 + t
            # After a stall, catch up paced, not in a burst JACK would drop.
            due = max(deadline, last_sent + min_gap_s)
            while True:
                remaining = due - now()
                if remaining <= 0.0:
                    break
                if stop is not None:
                    if stop.wait(remaining):
                        raise _Stopped
                else:
                    sleep(remaining)
            send(message)
            last_sent = now()
            lateness.append(last_sent - deadline)
            sent += 1
            kind = message.type
            if kind == "note_on" and message.velocity > 0:
                sounding.add((message.channel, message.note))
                channels.add(message.channel)
            elif kind in ("note_off", "note_on"):
                sounding.discard((message.channel, message.note))
            elif kind in ("start", "continue"):
                clock_running = True
            elif kind == "stop":
                clock_running = False
            if stop is not None and stop.is_set():
                raise _Stopped
    except (_Stopped, KeyboardInterrupt):
        interrupted = True
        for message in release_messages(sounding, channels, clock_running):
            send(message)
            sleep(min_gap_s)
    return PlayReport(
        sent=sent,
        total=len(events),
        interrupted=interrupted,
        t0=t0,
        elapsed_s=now() - t0,
        late_median_s=statistics.median(lateness) if lateness else 0.0,
        late_max_s=max(lateness) if lateness else 0.0,
    )


class _Stopped(Exception):
    """The stop event was set."""
