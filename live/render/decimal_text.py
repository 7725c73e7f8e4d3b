"""Fixed-point decimal text of a float table, built with numpy.

``rows_text(table, decimals)`` is the text of ``" ".join("%.{d}f" ...)``
per row, each row ending in a newline, byte for byte (``percent_rows``, the
reference): Python's ``%`` formats about two million floats a second on this
project's machines, and a five-minute BVH has a million.

How: each value becomes the integer of its last decimal, ``rint(x * 10**d)``
(what ``np.round(x, d)`` takes before it divides back), split into its whole
part and its decimals. Each value's field is 16 bytes, two little-endian
64-bit words looked up in tables: the sign and the whole part's digits
right-aligned in the first, the point, the decimals and the separator in the
second. A mask of the bytes each field uses keeps the text.

Why the digits are the same: ``np.round(x, d)`` is ``rint(x * 10**d) / 10**d``,
the double nearest ``k / 10**d`` for the integer k, and that double, printed
with d decimals, reads k again (its error is far under half a last digit for
|k| < 2**52; here |k| < 10**12). A value rounding to zero prints unsigned, as
the ``+ 0.0`` the writer adds before ``%`` makes it.
"""
from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

_MAX_WHOLE = 10 ** 6     # whole parts under this (the first word: a sign and 6 digits)
_MAX_DECIMALS = 6        # the second word: point, decimals, separator
_LUT_DECIMALS = 5        # a table of every 5-digit decimal run (100,000 words)
_WORD = np.dtype("<u8")
_ZERO, _POINT = ord("0"), ord(".")


def percent_rows(table: np.ndarray, decimals: Sequence[int]) -> str:
    """The reference: one ``%`` over all values (after rounding and ``+ 0.0``)."""
    table = np.array(table, dtype=float)
    count, width = table.shape
    for c, d in enumerate(decimals):
        table[:, c] = np.round(table[:, c], d)
    table += 0.0
    row = " ".join(f"%.{d}f" for d in decimals)
    return ((row + "\n") * count) % tuple(table.ravel().tolist())


@lru_cache(maxsize=8)
def _digit_words(places: int) -> np.ndarray:
    """For every integer below 10**places, its ``places`` digits as bytes
    0.. of a little-endian word (zero-padded on the left)."""
    n = np.arange(10 ** places, dtype=np.uint64)
    words = np.zeros(n.size, dtype=_WORD)
    for place in range(places):                         # last digit into the highest byte
        n, digit = np.divmod(n, np.uint64(10))
        words |= (digit + np.uint64(_ZERO)) << np.uint64(8 * (places - 1 - place))
    return words


def _head_words(top: int) -> tuple[np.ndarray, np.ndarray]:
    """For whole parts 0..top, unsigned then signed: the text right-aligned in
    a word (its high bytes), and a word whose bytes are 1 where the text is."""
    texts = [str(w) for w in range(top + 1)]
    texts += ["-" + t for t in texts]
    raw = b"".join(t.encode("ascii").rjust(8, b"\0") for t in texts)
    used = b"".join((b"\1" * len(t)).rjust(8, b"\0") for t in texts)
    return np.frombuffer(raw, dtype=_WORD), np.frombuffer(used, dtype=_WORD)


def _tail_words(frac: np.ndarray, decimals: int) -> np.ndarray:
    """The second word of each field: the point, ``decimals`` digits, then
    (byte 7) room for the separator, right-aligned in the word."""
    start = 7 - decimals - 1                            # the point's byte
    point = np.uint64(_POINT) << np.uint64(8 * start)
    if decimals <= _LUT_DECIMALS:
        return _digit_words(decimals)[frac] << np.uint64(8 * (start + 1)) | point
    lead = decimals - _LUT_DECIMALS                     # 6 decimals: one digit more, by hand
    high, low = np.divmod(frac, 10 ** lead)
    words = _digit_words(_LUT_DECIMALS)[high] << np.uint64(8 * (start + 1)) | point
    low = low.astype(np.uint64)
    for place in range(lead):
        low, digit = np.divmod(low, np.uint64(10))
        words |= (digit + np.uint64(_ZERO)) << np.uint64(8 * (6 - place))
    return words


def _runs(decimals: Sequence[int]) -> list[tuple[int, int, int]]:
    """(first column, end column, decimals) of each run of equal decimals."""
    runs: list[tuple[int, int, int]] = []
    for c, d in enumerate(decimals):
        if runs and runs[-1][2] == d:
            runs[-1] = (runs[-1][0], c + 1, d)
        else:
            runs.append((c, c + 1, int(d)))
    return runs


def rows_text(table: np.ndarray, decimals: Sequence[int]) -> str:
    """The text of ``percent_rows(table, decimals)``, built with numpy.

    ``decimals`` gives each column's decimals (0 < d <= 6). A table with a
    value that is not finite or whose whole part is a million or more falls
    back to ``%``."""
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(decimals):
        raise ValueError(f"a table (rows, {len(decimals)}) wanted, got {table.shape}")
    rows, cols = table.shape
    if not rows or not cols or not all(0 < d <= _MAX_DECIMALS for d in decimals):
        return percent_rows(table, decimals)
    magnitude = np.abs(table)
    if not magnitude.max() < _MAX_WHOLE:                  # also True for NaN
        return percent_rows(table, decimals)
    words = np.empty((rows, cols, 2), dtype=_WORD)
    used = np.empty((rows, cols, 2), dtype=_WORD)        # bytes 1 where the text is
    line_end = np.uint64(ord("\n") ^ ord(" ")) << np.uint64(56)
    for first, end, d in _runs(decimals):
        # |rint(x u)| is rint(|x| u): rint rounds half to even, symmetric in sign
        scaled = np.rint(magnitude[:, first:end] * 10.0 ** d)
        # int32 divides several times faster than int64 (BVH values fit it by far)
        k = scaled.astype(np.int32 if scaled.max() < 2.0 ** 31 else np.int64)
        whole = k // k.dtype.type(10 ** d)
        frac = k - whole * k.dtype.type(10 ** d)
        top = int(whole.max())
        head, head_used = _head_words(top)
        # a sign only where the value does not round to zero (as % after + 0.0)
        index = whole + ((table[:, first:end] < 0.0) & (k > 0)) * (top + 1)
        words[:, first:end, 0] = head[index]
        used[:, first:end, 0] = head_used[index]
        words[:, first:end, 1] = _tail_words(frac, d) | (np.uint64(ord(" ")) << np.uint64(56))
        used[:, first:end, 1] = np.frombuffer(bytes(8 - d - 2) + b"\1" * (d + 2), dtype=_WORD)[0]
    words[:, -1, 1] ^= line_end
    text = words.view(np.uint8).reshape(-1)[used.view(np.bool_).reshape(-1)]
    return text.tobytes().decode("ascii")
