"""The parameter selection behind the arrow keys (no GL, no window; the key
table itself is in ``keys.py``, which needs pyglet.window).

The view sends a change as ``control(name, value)`` and shows the value it
sent next to the one in force until a snapshot confirms it (the daemon
applies changes at the next segment, or refuses them with their bounds).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from live.view.state import Param

FINE = 0.2          # Shift: a fifth of a step
SENT_TTL_S = 2.0    # forget an unconfirmed change after this long


def clamp(value: float, lo: float, hi: float) -> float:
    return min(hi, max(lo, value))


@dataclass
class Selection:
    """Which parameter the arrows change, and what was sent but not yet seen."""

    index: int = 0
    sent: dict[str, tuple[float, float]] = field(default_factory=dict)  # name -> (value, when)

    def move(self, params: Sequence[Param], delta: int) -> None:
        if params:
            self.index = (self.index + delta) % len(params)

    def current(self, params: Sequence[Param]) -> Param | None:
        if not params:
            return None
        self.index %= len(params)
        return params[self.index]

    def nudge(self, params: Sequence[Param], direction: int, fine: bool,
              now: float) -> tuple[str, float] | None:
        """The (name, value) one step up or down from the latest known value."""
        p = self.current(params)
        if p is None:
            return None
        base = self.sent_value(p, now)
        step = p.increment * (FINE if fine else 1.0)
        value = round(clamp((p.value if base is None else base) + direction * step, p.lo, p.hi), 9)
        self.sent[p.name] = (value, now)
        return p.name, value

    def sent_value(self, p: Param, now: float) -> float | None:
        """The value sent for ``p`` that the snapshots do not show yet, if any."""
        entry = self.sent.get(p.name)
        if entry is None:
            return None
        value, when = entry
        if abs(value - p.value) <= 1e-9 or now - when > SENT_TTL_S:
            del self.sent[p.name]
            return None
        return value

    def unconfirmed(self, params: Sequence[Param], now: float) -> dict[str, float]:
        out = {}
        for p in params:
            v = self.sent_value(p, now)
            if v is not None:
                out[p.name] = v
        return out
