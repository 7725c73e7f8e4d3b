"""Fixed-point decimal text of a float table, compiled.

``rows_text(table, decimals)`` is the text of ``" ".join("%.{d}f" ...)``
per row, each row ending in a newline, byte for byte (``percent_rows``, the
reference): Python's ``%`` formats about two million floats a second on this
project's machines, and a five-minute BVH has a million; the kernel below
writes them in one pass, a few nanoseconds each, and the BVH's text is then
no longer most of a render.

How: each value becomes the integer of its last decimal, ``rint(x * 10**d)``
(what ``np.round(x, d)`` takes before it divides back), split into its whole
part and its decimals, whose digits are written straight into a byte buffer.

Why the digits are the same: ``np.round(x, d)`` is ``rint(x * 10**d) / 10**d``,
the double nearest ``k / 10**d`` for the integer k, and that double, printed
with d decimals, reads k again (its error is far under half a last digit for
|k| < 2**52; here |k| < 10**12). A value rounding to zero prints unsigned, as
the ``+ 0.0`` the writer adds before ``%`` makes it.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from live.jit import kernel

_MAX_WHOLE = 10 ** 6     # whole parts under this (at most 6 digits; else ``%``)
_MAX_DECIMALS = 6
_FIELD = 1 + 6 + 1 + _MAX_DECIMALS + 1   # sign, whole digits, point, decimals, separator
_SCALES = 10.0 ** np.arange(_MAX_DECIMALS + 1)       # exact powers of ten
_ZERO, _POINT, _MINUS, _SPACE, _NEWLINE = (ord(c) for c in "0.- \n")


def percent_rows(table: np.ndarray, decimals: Sequence[int]) -> str:
    """The reference: one ``%`` over all values (after rounding and ``+ 0.0``)."""
    table = np.array(table, dtype=float)
    count, width = table.shape
    for c, d in enumerate(decimals):
        table[:, c] = np.round(table[:, c], d)
    table += 0.0
    row = " ".join(f"%.{d}f" for d in decimals)
    return ((row + "\n") * count) % tuple(table.ravel().tolist())


def rows_text(table: np.ndarray, decimals: Sequence[int]) -> str:
    """The text of ``percent_rows(table, decimals)``, written by a kernel.

    ``decimals`` gives each column's decimals (0 < d <= 6). A table with a
    value that is not finite or whose whole part is a million or more falls
    back to ``%``."""
    table = np.ascontiguousarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(decimals):
        raise ValueError(f"a table (rows, {len(decimals)}) wanted, got {table.shape}")
    rows, cols = table.shape
    if not rows or not cols or not all(0 < d <= _MAX_DECIMALS for d in decimals):
        return percent_rows(table, decimals)
    if not np.abs(table).max() < _MAX_WHOLE:                  # also True for NaN
        return percent_rows(table, decimals)
    out = np.empty(rows * cols * _FIELD, dtype=np.uint8)
    used = _write(table, np.asarray(decimals, dtype=np.int64), _SCALES, out)
    return out[:used].tobytes().decode("ascii")


@kernel
def _write(table: np.ndarray, decimals: np.ndarray, scales: np.ndarray, out: np.ndarray) -> int:
    """Each value's field into ``out`` row by row; the bytes written."""
    at = 0
    rows, cols = table.shape
    for r in range(rows):
        for c in range(cols):
            d = decimals[c]
            x = table[r, c]
            # |rint(x u)| is rint(|x| u): rint rounds half to even, symmetric in sign
            k = np.int64(np.rint(abs(x) * scales[d]))
            if x < 0.0 and k > 0:
                out[at] = _MINUS
                at += 1
            unit = np.int64(scales[d])
            whole, frac = k // unit, k % unit
            digits = 1
            w = whole // 10
            while w > 0:
                digits += 1
                w //= 10
            for i in range(digits - 1, -1, -1):
                out[at + i] = _ZERO + whole % 10
                whole //= 10
            at += digits
            out[at] = _POINT
            for i in range(d, 0, -1):
                out[at + i] = _ZERO + frac % 10
                frac //= 10
            at += d + 1
            out[at] = _NEWLINE if c == cols - 1 else _SPACE
            at += 1
    return at
