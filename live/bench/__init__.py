"""The benchmarks, run as commands (``live-motion bench``); their figures are README.md's."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.bench.follow_replay import replay

__all__ = ["replay"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
