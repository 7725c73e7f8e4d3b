"""Notes -> segments: the objective f1-f4, the production prefix DP, the paper's
reference DP, the online segmenter with a look-ahead, and the JSON report."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.segmentation.dp import (
        Segment,
        best_boundaries,
        make_segment,
        segment_notes,
        total_cost,
    )
    from live.segmentation.objective import SegmentParams
    from live.segmentation.online import OnlineSegmenter, OnlineStats, simulate_online
    from live.segmentation.reference import brute_force, interval_dp
    from live.segmentation.report import beat_counts, segment_report, segment_table

__all__ = ["OnlineSegmenter", "OnlineStats", "Segment", "SegmentParams", "beat_counts",
           "best_boundaries", "brute_force", "interval_dp", "make_segment", "segment_notes",
           "segment_report", "segment_table", "simulate_online", "total_cost"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
