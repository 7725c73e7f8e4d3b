"""The live daemon: performers on injected time, the band, the frame clock,
live control and the control listener, run statistics."""
