"""A one-line progress bar on a terminal (silent otherwise), for the commands
that work through many frames (``render``) or many files (``batch``)."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

WIDTH = 30          # characters of the bar


def duration_text(seconds: float) -> str:
    """``1:02:03``, ``2:03`` or ``3 s``: a time left, as a person reads it."""
    whole = int(round(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}:{minutes:02d}:{secs:02d}"
    return f"{minutes}:{secs:02d}" if minutes else f"{secs} s"


class Progress:
    """``progress(done, total)`` redraws the bar; with ``rate``, also the items
    per second since the first call and the time left at that rate (from the
    clock ``now``)."""

    def __init__(self, stream: TextIO, label: str, enabled: bool, unit: str = "frames",
                 rate: bool = False, now: Callable[[], float] = time.monotonic) -> None:
        self.stream, self.label, self.enabled = stream, label, enabled
        self.unit, self.rate, self.now = unit, rate, now
        self.started: float | None = None
        self.drawn = 0          # length of the line last drawn, to blank what is left of it

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.started is None:
            self.started = self.now()
        fill = int(WIDTH * done / max(total, 1))
        line = f"{self.label} [{'#' * fill}{'.' * (WIDTH - fill)}] {done}/{total} {self.unit}"
        elapsed = self.now() - self.started
        if self.rate and done > 0 and elapsed > 0:
            per_s = done / elapsed
            line += f", {per_s:.1f}/s, {duration_text((total - done) / per_s)} left"
        self.stream.write("\r" + line + " " * max(0, self.drawn - len(line)))
        self.drawn = len(line)
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
