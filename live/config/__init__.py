"""Configuration: every section's defaults, bounds and comments stated once
(``sections``, with the key -> checker table ``SCHEMA``), the checker types
(``schema``) and the loader that lays a user's file over the defaults."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.config.loader import check_value, load_config, load_yaml, with_value
    from live.config.schema import Channel, Float, FloatList, Int, Text
    from live.config.sections import (
        AUTO_ANCHORS,
        AUTO_PRESET,
        NO_PRESET,
        SCHEMA,
        LiveSection,
        MidiSection,
        MotionSection,
        OscSection,
        SegmentSection,
        ThruSection,
        ViewSection,
        VmcSection,
        WebSection,
    )

__all__ = ["AUTO_ANCHORS", "AUTO_PRESET", "Channel", "Float", "FloatList", "Int", "LiveSection",
           "MidiSection", "MotionSection", "NO_PRESET", "OscSection", "SCHEMA", "SegmentSection",
           "Text", "ThruSection", "ViewSection", "VmcSection", "WebSection", "check_value",
           "load_config", "load_yaml", "with_value"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
