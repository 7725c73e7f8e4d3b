"""live-motion: expressive upper-body motion of a humanoid from MIDI, live.

One package per stage of the pipeline (README.md "How it works" has the map,
docs/DESIGN.md the design, docs/CONTRACTS.md what each stage hands the next):
``live.midi`` -> ``live.segmentation`` -> ``live.motion`` -> ``live.body`` ->
``live.output`` and ``live.render``, run live by ``live.runtime``, drawn by
``live.view``, configured by ``live.config``; ``live.commands`` is the CLI and
``live.bench`` the benchmarks.
"""
from __future__ import annotations

__version__ = "0.1.0"
