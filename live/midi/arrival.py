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

    def arrive(self, delta_s: float, seen: float, empty: float) -> tuple[ArrivalClock, float]:
        """The clock after one more message, and that message's stamp.

        ``delta_s``: rtmidi's delta time for it; ``seen``: the clock just
        after the poll that returned it; ``empty``: the clock just before the
        last poll that found the queue empty ahead of it."""
        since_first_us = self.since_first_us + round(delta_s * 1e6) if self.offset is not None else 0
        since_first = since_first_us * 1e-6
        upper = seen - since_first
        lower = empty - since_first
        offset = upper if self.offset is None else max(self.offset, lower)
        offset = min(offset, upper)
        stamp = max(self.last, offset + since_first)
        return ArrivalClock(offset, since_first_us, stamp), stamp
