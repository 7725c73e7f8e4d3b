"""What a tunable may hold, as data (mido ``checks.py`` style): the checker types.

Each checker returns the value converted (a list becomes a tuple) or raises
TypeError/ValueError whose text names the bounds ("a number in [0.0, 1.0]"),
which ``live.config.loader.check_value`` puts after "must be", so a bad value
is refused with its bounds before anything changes. The section records in
``live.config.sections`` give every key its default, its checker and its
comment; ``SCHEMA`` (``section.name`` -> checker) is derived there and can be
imported from here too.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class Float:
    lo: float
    hi: float

    def check(self, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"a number in [{self.lo}, {self.hi}]")
        try:
            number = float(value)
        except OverflowError:   # an integer of hundreds of digits
            raise ValueError(f"a number in [{self.lo}, {self.hi}]") from None
        if not self.lo <= number <= self.hi:
            raise ValueError(f"a number in [{self.lo}, {self.hi}]")
        return number


@dataclass(frozen=True, slots=True)
class Int:
    lo: int
    hi: int

    def check(self, value: Any) -> int:
        number: int
        if isinstance(value, int) and not isinstance(value, bool):
            number = value
        elif isinstance(value, float) and value.is_integer():
            number = int(value)
        else:
            raise TypeError(f"an integer in [{self.lo}, {self.hi}]")
        if not self.lo <= number <= self.hi:
            raise ValueError(f"an integer in [{self.lo}, {self.hi}]")
        return number


@dataclass(frozen=True, slots=True)
class Bool:
    def check(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise TypeError("true or false")
        return value


@dataclass(frozen=True, slots=True)
class Choice:
    values: tuple[str, ...]

    def check(self, value: Any) -> str:
        if not isinstance(value, str) or value not in self.values:
            raise ValueError("one of " + ", ".join(self.values))
        return value


@dataclass(frozen=True, slots=True)
class Channel:
    """A MIDI channel as musicians number it, 1-16, or ``auto`` where allowed."""

    auto: bool = True

    def check(self, value: Any) -> int | str:
        if self.auto and value == "auto":
            return "auto"
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 16:
            raise ValueError("a channel 1-16" + (" or auto" if self.auto else ""))
        return value


@dataclass(frozen=True, slots=True)
class OptionalFloat:
    """A number in bounds, or ``auto`` (derived at run time)."""

    lo: float
    hi: float

    def check(self, value: Any) -> float | str:
        if value == "auto":
            return "auto"
        return Float(self.lo, self.hi).check(value)


@dataclass(frozen=True, slots=True)
class FloatList:
    length: int
    lo: float
    hi: float

    @property
    def item(self) -> Float:
        """The checker of one entry (a live change sets one, ``w2``)."""
        return Float(self.lo, self.hi)

    def check(self, value: Any) -> tuple[float, ...]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != self.length:
            raise TypeError(f"a list of {self.length} numbers in [{self.lo}, {self.hi}]")
        item = self.item
        try:
            return tuple(item.check(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f"a list of {self.length} numbers in [{self.lo}, {self.hi}]") from None


@dataclass(frozen=True, slots=True)
class Text:
    """A short free string (a name, a host:port). Never a path to run or load code."""

    max_len: int = 200

    def check(self, value: Any) -> str:
        if not isinstance(value, str) or len(value) > self.max_len:
            raise TypeError(f"a string of at most {self.max_len} characters")
        return value
