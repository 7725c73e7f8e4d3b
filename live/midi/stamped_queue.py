"""The stamped queue an input fills: each received message with its arrival
time on ``time.perf_counter``, for a worker thread to drain."""
from __future__ import annotations

import queue
import time
from collections.abc import Callable
from dataclasses import dataclass

import mido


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
