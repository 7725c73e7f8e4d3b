"""The layering, written once: the package's stages in import order, each
importing only from its own layer or those below it, and no cycle between
modules (imports inside functions count: they are how a cycle hides).
docs/CONTRACTS.md describes the layers; CONTRIBUTING.md the rule."""
from __future__ import annotations

import ast
from pathlib import Path

from tests.support.layers import LAYERS

LIVE = Path(__file__).resolve().parent.parent / "live"


def _modules() -> dict[str, Path]:
    out = {}
    for path in LIVE.rglob("*.py"):
        parts = list(path.relative_to(LIVE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``path`` imports, anywhere in it (a
    ``from package import submodule`` counts as the submodule)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name in modules}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in modules:
            subs = {f"{node.module}.{a.name}" for a in node.names} & modules.keys()
            if subs and len(subs) == len(node.names):
                found |= subs
            else:
                found.add(node.module)
    return found


def _layer(module: str) -> int:
    for k, names in enumerate(LAYERS):
        if any(module == n or (n != "live" and module.startswith(n + ".")) for n in names):
            return k
    raise AssertionError(f"{module} is in no layer of tests/support/layers.py")


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {m: _imports(p, modules) - {m} for m, p in modules.items()}


def test_every_import_goes_down_the_layers() -> None:
    upward = [f"{m} imports {t}" for m, targets in _graph().items() for t in sorted(targets)
              if _layer(t) > _layer(m)]
    assert not upward, "\n".join(upward)


def test_no_two_modules_import_each_other_round_a_cycle() -> None:
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:      # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                cycles.append(sorted(group))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, "\n".join(" <-> ".join(c) for c in cycles)


def test_the_layers_name_every_package() -> None:
    for module in _modules():
        _layer(module)
