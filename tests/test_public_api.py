"""Each subpackage's public API is its ``__init__``'s ``__all__``: what other
packages import from its modules and what docs/CONTRACTS.md cites of them,
each name found in the module the ``__init__`` hands it out from; and the
README's "How it works" map and docs/CONTRACTS.md's list of stages name the
packages in tests/support/layers.py's order. Read as text: nothing is imported."""
from __future__ import annotations

import ast
import re
from pathlib import Path

from tests.support.layers import LAYERS

ROOT = Path(__file__).resolve().parent.parent
LIVE = ROOT / "live"
CONTRACTS = ROOT / "docs/CONTRACTS.md"
PACKAGES = [name for layer in LAYERS for name in layer
            if name.count(".") == 1 and (LIVE / name.split(".")[1] / "__init__.py").exists()]


def _tree(module: str) -> ast.Module:
    path = LIVE.joinpath(*module.split(".")[1:])
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    return ast.parse(path.read_text(encoding="utf-8"))


def _defined(module: str, imported: bool = True) -> set[str]:
    """The names a module binds at its top level (or under ``if TYPE_CHECKING:``),
    those it imports too unless not ``imported``."""
    out: set[str] = set()
    body = _tree(module).body
    body = body + [n for node in body if isinstance(node, ast.If) for n in node.body]
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.Assign):
            out |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
        elif isinstance(node, ast.ImportFrom) and imported:
            out |= {a.asname or a.name for a in node.names}
    return out


def _all(package: str) -> list[str]:
    for node in _tree(package).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in node.targets):
            return list(ast.literal_eval(node.value))
    raise AssertionError(f"{package}/__init__.py has no __all__")


def _homes(package: str) -> dict[str, tuple[str, str]]:
    """Name -> (the module the package's ``__init__`` imports it from, its name there)."""
    out = {}
    for node in ast.walk(_tree(package)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(package + "."):
            out.update({a.asname or a.name: (node.module, a.name) for a in node.names})
    return out


def _submodules(package: str) -> set[str]:
    folder = LIVE / package.split(".")[1]
    return {p.stem for p in folder.glob("*.py")} | {p.name for p in folder.iterdir() if p.is_dir()}


def _public(package: str, module: str, name: str) -> bool:
    """A name ``module`` defines that the package can hand out: not private,
    not a submodule's name (the submodule would shadow it)."""
    return not name.startswith("_") and name not in _submodules(package) \
        and name in _defined(module, imported=False)


def test_every_package_hands_out_its_all_from_where_it_lives() -> None:
    for package in PACKAGES:
        names, homes, own = _all(package), _homes(package), _defined(package)
        assert names == sorted(set(names), key=names.index), f"{package}: __all__ repeats a name"
        missing = [n for n in names if n not in own]
        assert not missing, f"{package}.__all__ names what its __init__ does not have: {missing}"
        wrong = [n for n, (m, there) in homes.items() if n in names and there not in _defined(m)]
        assert not wrong, f"{package}: not in the modules it imports them from: {wrong}"


def test_what_other_packages_import_is_public() -> None:
    missing = []
    for path in LIVE.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        mine = ".".join(parts[:2]) if len(parts) > 2 else None
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module):
                continue
            package = ".".join(node.module.split(".")[:2])
            if package in PACKAGES and package != mine and node.module != package:
                missing += [f"{path.relative_to(ROOT)}: {node.module}.{a.name}" for a in node.names
                            if _public(package, node.module, a.name) and a.name not in _all(package)]
    assert not missing, "not in their package's __all__:\n" + "\n".join(sorted(set(missing)))


def test_what_contracts_cites_is_public() -> None:
    text = CONTRACTS.read_text(encoding="utf-8")
    missing = []
    for section in re.split(r"^## ", text, flags=re.M)[1:]:
        head, body = section.split("\n", 1)
        cited = set(re.findall(r"`([A-Za-z_]\w*)", body))
        for module in re.findall(r"live\.[a-z_]+\.[a-z_]+", head):
            package = ".".join(module.split(".")[:2])
            missing += [f"{module}.{n}" for n in sorted(cited)
                        if _public(package, module, n) and n not in _all(package)]
    assert not missing, "cited in docs/CONTRACTS.md, not in __all__: " + ", ".join(missing)


def _map(path: Path, start: str, item: str) -> list[str]:
    """The packages a list after ``start`` names, in order (``item`` matches one)."""
    text = path.read_text(encoding="utf-8")
    lines = text[text.index(start):].splitlines()[1:]
    out = []
    for line in lines:
        m = re.match(item, line)
        if m:
            out.append(m.group(1))
        elif out and not line.startswith(" "):
            break
    return out


def test_the_docs_maps_name_the_packages_in_layer_order() -> None:
    readme = _map(ROOT / "README.md", "The packages, in import order", r"- `live/([a-z_]+)`")
    contracts = _map(CONTRACTS, "The stages, in import order",
                     r"- `live\.([a-z_]+)`")
    layer = {p.split(".")[1]: k for k, names in enumerate(LAYERS) for p in names if "." in p}
    for name, listed in (("README.md's map", readme), ("docs/CONTRACTS.md's stages", contracts)):
        assert sorted(listed) == sorted(p.split(".")[1] for p in PACKAGES), name
        assert [layer[p] for p in listed] == sorted(layer[p] for p in listed), name
