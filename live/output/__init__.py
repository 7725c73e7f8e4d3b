"""Poses and cues out: VMC and plain OSC encodings (pure) and the sinks that
send them, with MIDI thru."""
