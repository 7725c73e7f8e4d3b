"""live-motion: expressive upper-body motion of a humanoid from MIDI, live.

One package per stage of the pipeline (README.md "How it works" has the map,
docs/DESIGN.md the design, docs/CONTRACTS.md what each stage hands the next):
``live.midi`` -> ``live.segmentation`` -> ``live.motion`` -> ``live.body`` ->
``live.output`` and ``live.render``, run live by ``live.runtime``, drawn by
``live.view``, configured by ``live.config``; ``live.commands`` is the CLI and
``live.bench`` the benchmarks.
"""
from __future__ import annotations

import ast
import importlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__version__ = "0.1.0"


def lazy_exports(package: str, init_file: str, public: list[str]) -> Callable[[str], Any]:
    """A package's module ``__getattr__`` (PEP 562) handing out the public
    names its ``__init__`` imports under ``TYPE_CHECKING``, each from its
    module when first asked for: those imports state each name's home once
    and type it, and importing one module of a package does not import the
    rest (``live-motion segment`` loads no rtmidi, ``render`` no daemon).
    ``public`` is the package's ``__all__``: those names and any its
    ``__init__`` defines itself."""
    homes: dict[str, tuple[str, str]] = {}
    for node in ast.parse(Path(init_file).read_text(encoding="utf-8")).body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            for imp in node.body:
                if isinstance(imp, ast.ImportFrom) and imp.module:
                    homes.update({a.asname or a.name: (imp.module, a.name) for a in imp.names})
    unknown = set(public) - set(homes) - set(vars(sys.modules[package]))
    if unknown:
        raise ImportError(f"{package}.__all__ names what it does not have: {sorted(unknown)}")

    def __getattr__(name: str) -> Any:
        if name not in homes:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = homes[name]
        return getattr(importlib.import_module(module), attr)
    return __getattr__
