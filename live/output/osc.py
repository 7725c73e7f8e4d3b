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


def bundle_groups(sizes: Sequence[int], limit: int = DEFAULT_BUNDLE_LIMIT) -> list[tuple[bool, tuple[int, ...]]]:
    """How :func:`pack_bundles` packs messages of these sizes: each datagram
    as (a bundle?, the indices of its messages)."""
    groups: list[tuple[bool, tuple[int, ...]]] = []
    current: list[int] = []
    size = BUNDLE_OVERHEAD
    for i, n in enumerate(sizes):
        need = 4 + n
        if BUNDLE_OVERHEAD + need > limit:
            if current:
                groups.append((True, tuple(current)))
                current, size = [], BUNDLE_OVERHEAD
            groups.append((False, (i,)))
            continue
        if size + need > limit:
            groups.append((True, tuple(current)))
            current, size = [], BUNDLE_OVERHEAD
        current.append(i)
        size += need
    if current:
        groups.append((True, tuple(current)))
    return groups


def pack_bundles(messages: Sequence[bytes], limit: int = DEFAULT_BUNDLE_LIMIT) -> list[bytes]:
    """Pack messages in order into as few bundles of at most ``limit`` bytes as
    fit; a message too big for any bundle goes alone, unbundled."""
    out: list[bytes] = []
    for bundled, indices in bundle_groups([len(m) for m in messages], limit):
        if not bundled:
            out.append(messages[indices[0]])
            continue
        parts = [BUNDLE_HEADER]
        for i in indices:
            parts.append(struct.pack(">i", len(messages[i])))
            parts.append(messages[i])
        out.append(b"".join(parts))
    return out


class FixedPacking:
    """The datagrams of a frame whose messages keep their heads (address,
    type tags, a name) and the sizes of their tails (the numbers) from frame
    to frame, worked out once: what :func:`pack_bundles` (``bundled``) or one
    datagram per message would make of them. A frame is then its tails laid
    end to end in one buffer, cut and joined between constant runs, byte for
    byte what packing its messages would give (tests/test_vmc.py)."""

    __slots__ = ("size", "_datagrams")

    def __init__(self, heads: Sequence[bytes], tail_sizes: Sequence[int], bundled: bool,
                 limit: int = DEFAULT_BUNDLE_LIMIT) -> None:
        sizes = [len(h) + n for h, n in zip(heads, tail_sizes, strict=True)]
        offsets = [0]
        for n in tail_sizes:
            offsets.append(offsets[-1] + n)
        self.size = offsets[-1]        # the buffer's length
        groups = bundle_groups(sizes, limit) if bundled else [(False, (i,)) for i in range(len(sizes))]
        datagrams = []
        for in_bundle, indices in groups:
            runs: list[bytes] = []
            cuts: list[tuple[int, int]] = []
            run = BUNDLE_HEADER if in_bundle else b""
            for i in indices:
                if in_bundle:
                    run += struct.pack(">i", sizes[i])
                run += heads[i]
                if tail_sizes[i]:
                    runs.append(run)
                    cuts.append((offsets[i], offsets[i + 1]))
                    run = b""
            datagrams.append((tuple(runs), tuple(cuts), run))
        self._datagrams = tuple(datagrams)

    def pack(self, buffer: bytes) -> list[bytes]:
        """The datagrams of one frame; ``buffer``: every message's tail, in order."""
        if len(buffer) != self.size:
            raise ValueError(f"a frame's tails are {self.size} bytes, got {len(buffer)}")
        out = []
        for runs, cuts, last in self._datagrams:
            pieces = []
            for run, (a, b) in zip(runs, cuts, strict=True):
                pieces.append(run)
                pieces.append(buffer[a:b])
            pieces.append(last)
            out.append(b"".join(pieces))
        return out
