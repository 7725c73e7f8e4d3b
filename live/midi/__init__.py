"""MIDI in: the tolerant file reader, songs, the note model, ports, sources and
the file player (a MIDI file played into a port as a sequencer does)."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.midi.apis import API_CHOICES, list_ports, resolve_api
    from live.midi.edits import retempoed
    from live.midi.file_player import DEFAULT_MIN_GAP_S, play, release_messages, schedule
    from live.midi.lead import Followed, LiveLead
    from live.midi.notes import (
        NOTES_OFF_CONTROLS,
        ClockAt,
        Note,
        NoteTracker,
        TrackerStats,
        retune_tracker,
        tracker_from_config,
    )
    from live.midi.output_port import MidiOutput, open_output
    from live.midi.polled_input import MidiInput, open_input
    from live.midi.smf import MidiData, TimedMessage, read_midi, read_midi_bytes
    from live.midi.song import DEMO_FILE, DEMO_NAME, Song, load_song, pick_channels, resolve_path
    from live.midi.sources import FileSource, PortSource
    from live.midi.stamped_queue import StampedMessage, StampedQueue
    from live.midi.tempo import WINDOW_S

__all__ = ["API_CHOICES", "ClockAt", "DEFAULT_MIN_GAP_S", "DEMO_FILE", "DEMO_NAME", "FileSource",
           "Followed", "list_ports", "LiveLead", "load_song", "MidiData", "MidiInput",
           "MidiOutput", "Note", "NOTES_OFF_CONTROLS", "NoteTracker", "open_input", "open_output",
           "pick_channels", "play", "PortSource", "read_midi", "read_midi_bytes",
           "release_messages", "resolve_api", "resolve_path", "retempoed", "retune_tracker",
           "schedule", "Song", "StampedMessage", "StampedQueue", "TimedMessage",
           "tracker_from_config", "TrackerStats", "WINDOW_S"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
