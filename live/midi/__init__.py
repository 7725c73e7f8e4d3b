"""MIDI in: the tolerant file reader, songs, the note model, ports, sources and
the file player (a MIDI file played into a port as a sequencer does)."""
