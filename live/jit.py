"""The one way a hot stage is compiled: numba's ``njit``, cached on disk and
releasing the interpreter's lock (docs/DESIGN.md §7).

``kernel`` is the decorator every compiled function in the package uses, so
the options are stated once: ``cache`` (the first run after an install
compiles and writes the machine code next to the module, or into
``NUMBA_CACHE_DIR``; later runs load it), ``nogil`` (the frame thread and the
planner run side by side), ``error_model="numpy"`` (a division by zero gives
inf or nan as numpy would, without a check per division). No ``fastmath``:
the compiled sums are the plain IEEE ones, so the motion is the same as the
arithmetic written out in Python. ``NUMBA_DISABLE_JIT=1`` runs every kernel
as the plain Python it is written in.

Only the stages import this module; commands that need no kernel (``ports``,
``segment``, ``--help``) never import numba (tests/test_kernels_import.py).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

def kernel(fn: F) -> F:
    """Compile ``fn`` (on first call, cached on disk)."""
    compiled = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    return compiled  # type: ignore[return-value]  # a Dispatcher calls as fn does


def inline_kernel(fn: F) -> F:
    """``kernel`` for a small helper of other kernels: inlined into each
    caller when that compiles, never compiled on its own there (each
    separately compiled function costs a fraction of a second on the first
    run; see docs/DESIGN.md §7)."""
    compiled = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)
    return compiled  # type: ignore[return-value]  # a Dispatcher calls as fn does


def parallel_kernel(fn: F) -> F:
    """``kernel`` with ``numba.prange`` loops run on threads."""
    compiled = numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)(fn)
    return compiled  # type: ignore[return-value]  # a Dispatcher calls as fn does


prange = numba.prange
