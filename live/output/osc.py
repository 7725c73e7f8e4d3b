"""OSC 1.0 encoding: strings, messages and bundles, big-endian and 4-byte
aligned; pure, no sockets. Both output schemes (``live.output.vmc``,
``live.output.osc_plain``) are built from these."""
from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

BUNDLE_HEADER = b"#bundle\x00" + struct.pack(">Q", 1)  # time tag 1 = immediately
BUNDLE_OVERHEAD = len(BUNDLE_HEADER)
DEFAULT_BUNDLE_LIMIT = 1200


def osc_string(text: str) -> bytes:
    raw = text.encode("utf-8") + b"\x00"
    return raw + b"\x00" * (-len(raw) % 4)


def osc_message(address: str, *args: int | float | str) -> bytes:
    """One OSC message; ints as ``i``, floats as float32 ``f`` (never ``d``), str as ``s``."""
    tags = [","]
    payload: list[bytes] = []
    for arg in args:
        if isinstance(arg, (int, np.integer)):  # bool too: True is 1
            tags.append("i")
            payload.append(struct.pack(">i", int(arg)))
        elif isinstance(arg, (float, np.floating)):
            tags.append("f")
            payload.append(struct.pack(">f", float(arg)))
        elif isinstance(arg, str):
            tags.append("s")
            payload.append(osc_string(arg))
        else:
            raise TypeError(f"OSC argument of unsupported type {type(arg).__name__}")
    return osc_string(address) + osc_string("".join(tags)) + b"".join(payload)


def pack_bundles(messages: Sequence[bytes], limit: int = DEFAULT_BUNDLE_LIMIT) -> list[bytes]:
    """Pack messages in order into as few bundles of at most ``limit`` bytes as
    fit; a message too big for any bundle goes alone, unbundled."""
    out: list[bytes] = []
    parts: list[bytes] = [BUNDLE_HEADER]
    size = BUNDLE_OVERHEAD
    for msg in messages:
        need = 4 + len(msg)
        if BUNDLE_OVERHEAD + need > limit:
            if len(parts) > 1:
                out.append(b"".join(parts))
                parts, size = [BUNDLE_HEADER], BUNDLE_OVERHEAD
            out.append(msg)
            continue
        if size + need > limit:
            out.append(b"".join(parts))
            parts, size = [BUNDLE_HEADER], BUNDLE_OVERHEAD
        parts.append(struct.pack(">i", len(msg)))
        parts.append(msg)
        size += need
    if len(parts) > 1:
        out.append(b"".join(parts))
    return out
