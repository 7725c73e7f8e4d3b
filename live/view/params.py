"""The paper's GUI as data: which tunables the view offers, by control name.

``gui_params(config)`` builds the ``Param`` list a publisher puts into its
``ViewState`` from a loaded config: values from the config, bounds from
``SCHEMA``, derived from the section records of ``live.config.sections``.
Names are the live control names (``w1``..``w4`` for the segment weights,
dotted keys otherwise) that ``control(name, value)`` gets.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from live.config.sections import SCHEMA
from live.view.state import Param

# (control name, config key, list index or None, HUD label, step of one key press)
GUI_PARAMS: tuple[tuple[str, str, int | None, str, float], ...] = (
    ("w1", "segment.weights", 0, "w1 end on beat", 0.1),
    ("w2", "segment.weights", 1, "w2 pitch range", 0.1),
    ("w3", "segment.weights", 2, "w3 beat density", 0.1),
    ("w4", "segment.weights", 3, "w4 duration", 0.1),
    ("motion.l1", "motion.l1", None, "L1 approach", 0.02),
    ("motion.l2", "motion.l2", None, "L2 drop", 0.02),
    ("motion.bounce", "motion.bounce", None, "bounce", 0.05),
    ("motion.sweep", "motion.sweep", None, "x scale", 0.05),
    ("motion.y_scale", "motion.y_scale", None, "y scale", 0.005),
)


def gui_params(config: Mapping[str, Any], pending: Mapping[str, float] | None = None
               ) -> tuple[Param, ...]:
    """The GUI's parameters with their current values; names in ``pending``
    are marked as waiting for the next segment."""
    out = []
    for name, key, index, label, step in GUI_PARAMS:
        spec = SCHEMA[key]
        section, _, field = key.partition(".")
        value = config[section][field]
        if index is not None:
            value = value[index]
        out.append(Param(name, float(value), float(spec.lo), float(spec.hi), step, label,
                         pending=name in (pending or {})))
    return tuple(out)
