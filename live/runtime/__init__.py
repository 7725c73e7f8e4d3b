"""The live daemon: performers on injected time, the band, the frame clock,
live control and the control listener, run statistics."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.runtime.band import PerformerSetup, build_performers, parse_endpoint
    from live.runtime.daemon import Daemon, RunOptions
    from live.runtime.frame_clock import FrameClock, realtime_priority
    from live.runtime.performer import PLAN_MARGIN_S, Performer
    from live.runtime.reactive import LIVE_LOOKAHEAD_S, ReactivePerformer
    from live.runtime.run_stats import write_stats
    from live.runtime.snapshot import DaemonSnapshot

__all__ = ["Daemon", "DaemonSnapshot", "FrameClock", "LIVE_LOOKAHEAD_S", "PLAN_MARGIN_S",
           "Performer", "PerformerSetup", "ReactivePerformer", "RunOptions", "build_performers",
           "parse_endpoint", "realtime_priority", "write_stats"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
