"""What each key may hold: ``section.name`` -> checker, derived from the
section records in ``live.config.sections`` (where each key's default, bounds
and comment are stated), so a bad value is refused with its bounds before
anything changes. The checker types are re-exported for callers that inspect
the table (the fault tests, the live control)."""
from __future__ import annotations

from typing import Any

from live.config.checks import (
    Bool,
    Channel,
    Choice,
    Float,
    FloatList,
    Int,
    OptionalFloat,
    Text,
)
from live.config.sections import schema_table

__all__ = ["SCHEMA", "Bool", "Channel", "Choice", "Float", "FloatList", "Int", "OptionalFloat",
           "Text"]

SCHEMA: dict[str, Any] = schema_table()
