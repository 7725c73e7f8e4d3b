"""A process made ready to render many files in a row (``live.corpus.pool``).

Two costs of the interpreter's memory that a render pays per file, found by
profiling the batch (synthetic corpus, 40 files, one process):

- **Page faults.** glibc hands an allocation over 128 KiB (a piece's frame
  arrays, its text outputs) to ``mmap`` and returns it to the system when it is
  freed, so every file faults its arrays in afresh: about 7,000 minor faults a
  file, a tenth of the CPU time in the kernel zeroing pages, and page zeroing
  is memory traffic the two cores share. ``keep_freed_memory`` raises the
  thresholds so freed memory stays in the heap for the next file (faults down
  25x; glibc only, a no-op elsewhere).
- **The collector walking the package.** Each full collection walks every
  object the imports made (numpy, scipy, mido, the package: about 10 % of a
  file's CPU time), and in a forked worker it writes to the pages it shares
  with the parent, which the kernel then copies. ``frozen`` moves the objects
  made so far out of the collector's sight for the batch (``gc.freeze``), so
  the workers forked inside it inherit a heap the collector never walks.
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import gc
import logging
from collections.abc import Iterator

log = logging.getLogger(__name__)

_M_TRIM_THRESHOLD = -1       # glibc's malloc.h
_M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 32 << 20    # glibc's largest (DEFAULT_MMAP_THRESHOLD_MAX on 64-bit)
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD


@functools.cache
def keep_freed_memory() -> bool:
    """Tell glibc's allocator to keep freed blocks of up to 32 MiB for reuse
    (once per process; inherited by forked children); whether it took."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):         # not glibc (musl, macOS): its defaults stand
        return False
    took = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and \
        bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    log.debug("malloc thresholds %s", "set" if took else "refused")
    return took


@contextlib.contextmanager
def frozen() -> Iterator[None]:
    """The objects alive now out of the collector's sight until the block ends,
    then back in its care. No collection first: under load it took 0.1 s, and
    the first file waits for it."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
