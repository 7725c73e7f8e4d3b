"""Port names: the one a user's words match, and the name a just-opened
virtual port shows to others.

Names match case-insensitively by substring: an exact name wins, then a single
substring match; none or several give a one-line :class:`PortError` that lists
the ports there are. Virtual ports belong to the JACK/ALSA client
``live-motion`` (a second one becomes ``live-motion-01``), so a virtual output
``replay`` is seen by others as the input ``live-motion:replay``.
"""
from __future__ import annotations

from live.errors import PortError

CLIENT_NAME = "live-motion"


def match_port(wanted: str, names: tuple[str, ...] | list[str], kind: str = "port") -> str:
    """The one name matching ``wanted`` (exact, else case-insensitive substring)."""
    if wanted in names:
        return wanted
    needle = wanted.casefold()
    hits = [n for n in names if needle in n.casefold()]
    if len(hits) == 1:
        return hits[0]
    listing = ", ".join(repr(n) for n in names) if names else "none"
    if not hits:
        raise PortError(f"no MIDI {kind} matches {wanted!r}; available: {listing}")
    raise PortError(f"{wanted!r} matches several MIDI {kind}s ({', '.join(map(repr, hits))}); be more specific")


def new_port_name(before: set[str], after: tuple[str, ...], short: str) -> str | None:
    """The name a just-opened virtual port shows to others (it may get a
    numbered client name such as ``live-motion-01``)."""
    fresh = [n for n in after if n not in before]
    for n in fresh:
        if n.endswith(":" + short) or n.endswith(short):
            return n
    return fresh[0] if len(fresh) == 1 else None
