"""Helpers the tests share: a private JACK server, daemon processes, OSC
decoding, fault and fuzz kits, hypothesis strategies, motion checks."""
