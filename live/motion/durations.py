"""Notated durations compared on the tick grid.

Note durations are in sixteenths computed from seconds and tempo, so a
notated quarter arrives as 3.9999999999999982, 4.000000000000001 or, one
tick short at 480 PPQ, 3.9917. A gesture must not depend on that noise:
two durations closer than ``GRID_TOL`` are the same notated value. Every
long-note and staccato decision goes through these two functions.
"""
from __future__ import annotations

# Half a tick at 96 ticks per quarter (4 / 96 / 2 sixteenths), the coarsest
# grid files use: durations that close are one notated value on any grid.
GRID_TOL = 1.0 / 48.0


def longer(duration: float, limit: float) -> bool:
    """``duration`` is notated longer than ``limit`` (both in sixteenths)."""
    return duration > limit + GRID_TOL


def shorter(duration: float, limit: float) -> bool:
    """``duration`` is notated shorter than ``limit`` (both in sixteenths)."""
    return duration < limit - GRID_TOL
