"""Arrival times of polled MIDI, rebuilt from rtmidi's delta times.

Polled (not called back), a message is seen some time after JACK's process
thread received it. rtmidi stamps each message in that thread with the time
since the one before (``jack_get_time``, whole microseconds), so the arrival
times are known up to one constant: ``arrival = offset + since_first``, where
``since_first`` sums the deltas. Every poll bounds that offset: a message seen
at ``seen`` arrived no later (``offset <= seen - since_first``), and one that
was not there when the queue was last found empty at ``empty`` arrived after
(``offset >= empty - since_first``). The estimate keeps to the tightest upper
bound it has met, raised only when a lower bound proves it too early: the
error is the shortest poll delay seen so far (microseconds once a few
messages came at random phases of the poll), not each message's own delay.
JACK's clock and ``time.perf_counter`` are both CLOCK_MONOTONIC on Linux, so
the offset holds; if they drifted, the two bounds pull the estimate along.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class ArrivalClock:
    """Where the stamps stand after the messages seen so far."""

    offset: float | None = None     # arrival = offset + since_first_us * 1e-6 (None: nothing yet)
    since_first_us: int = 0         # the last message's rtmidi time since the first, in us
    last: float = -math.inf         # the last stamp given (stamps never go back)

    def stamps(self, polled: list[tuple[float, float]], empty: float) -> tuple[ArrivalClock, list[float]]:
        """The clock after the messages of one poll, and their stamps.

        ``polled``: ``(delta_s, seen)`` for each message, oldest first, with
        rtmidi's delta time for it and the clock just after the call that
        returned it; ``empty``: the clock just before the last call that
        found the ring empty ahead of them."""
        offset, since_first_us, last = self.offset, self.since_first_us, self.last
        out = []
        for delta_s, seen in polled:
            if offset is None:
                offset = seen
            else:
                since_first_us += round(delta_s * 1e6)
                since_first = since_first_us * 1e-6
                offset = min(max(offset, empty - since_first), seen - since_first)
            last = max(last, offset + since_first_us * 1e-6)
            out.append(last)
        return ArrivalClock(offset, since_first_us, last), out
