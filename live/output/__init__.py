"""Poses and cues out: VMC and plain OSC encodings (pure) and the sinks that
send them, with MIDI thru."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.output.blend import BLEND_NAMES, FaceLayout, face_messages
    from live.output.sink import (
        BeatCue,
        Cue,
        FeedStats,
        Frame,
        MidiCue,
        NoteCue,
        SegmentCue,
        Sink,
        SinkStats,
        TempoCue,
        ThruStats,
        WebStats,
    )
    from live.output.sinks import MidiThru, OscSink, UdpSink, VmcSink
    from live.output.vmc import VmcEncoder, VmcLayout, frame_bytes

__all__ = ["BeatCue", "BLEND_NAMES", "Cue", "FaceLayout", "face_messages", "FeedStats", "Frame", "frame_bytes", "MidiCue",
           "MidiThru", "NoteCue", "OscSink", "SegmentCue", "Sink", "SinkStats", "TempoCue",
           "ThruStats", "UdpSink", "VmcEncoder", "VmcLayout", "VmcSink", "WebStats"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
