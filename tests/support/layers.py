"""The package's layers, bottom to top (tests/test_layers.py checks the
imports keep them; CONTRIBUTING.md "Layering" states the rule)."""
from __future__ import annotations

# bottom to top; a layer of several packages lets them import each other
LAYERS: tuple[tuple[str, ...], ...] = (
    ("live", "live.errors", "live.jit"),
    ("live.config",),
    ("live.midi",),
    ("live.segmentation",),
    ("live.body",),
    ("live.motion",),
    ("live.output",),
    ("live.web",),
    ("live.render",),
    ("live.corpus",),
    ("live.runtime",),
    ("live.view",),
    ("live.bench", "live.commands"),
    ("live.cli", "live.__main__"),
)
