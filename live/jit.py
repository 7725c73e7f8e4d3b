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

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import numba
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import Dispatcher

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


@contextmanager
def plain_python() -> Iterator[None]:
    """Inside, every kernel of the imported ``live`` modules runs as the plain
    Python it is written in (``NUMBA_DISABLE_JIT=1`` for a moment): nothing
    is compiled or loaded, so a few calls cost milliseconds where a first
    compiled call can cost seconds (the daemon's ready pose while its kernels
    load, live/runtime/warm_up.py). Kernels call each other by their
    modules' names, so each name is pointed at the plain function and back
    after. No compile runs meanwhile (numba reads the same names); only for
    when no other thread runs kernels."""
    swapped = [(module, name, value)
               for module_name, module in list(sys.modules.items())
               if module_name == "live" or module_name.startswith("live.")
               for name, value in list(vars(module).items()) if isinstance(value, Dispatcher)]
    with global_compiler_lock:
        for module, name, value in swapped:
            setattr(module, name, value.py_func)
        try:
            yield
        finally:
            for module, name, value in swapped:
                setattr(module, name, value)
