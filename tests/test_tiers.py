"""The suite's layout and tiers (tests/conftest.py): helpers live in
tests/support and no test module imports another; a plain run is the fast
tier, and ``--all`` (or CI) adds the realtime and slow tests."""
from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
COLLECTED = re.compile(r"^(tests/test_\w+\.py)::", re.MULTILINE)


def imported_modules(path: Path) -> set[str]:
    """Every module ``path`` imports, at the top or inside a function."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{alias.name}" for alias in node.names)
    return out


def test_no_test_module_imports_another():
    offenders = {}
    for path in sorted(TESTS.rglob("*.py")):
        if "node_modules" in path.parts:
            continue
        tests_imported = sorted(m for m in imported_modules(path)
                                if re.match(r"tests\.test_\w+", m))
        if tests_imported:
            offenders[str(path.relative_to(ROOT))] = tests_imported
    assert not offenders, f"helpers belong in tests/support: {offenders}"


def collect(*args: str) -> tuple[set[str], str]:
    """The test modules a run from the repository's root would run, and pytest's output."""
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    done = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0",
                           "-p", "no:cacheprovider", *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return set(COLLECTED.findall(done.stdout)), done.stdout


def test_a_plain_run_is_the_fast_tier_and_all_adds_the_rest():
    fast, fast_out = collect()
    every, _ = collect("--all")
    # wholly realtime or slow modules are left out of the fast tier ...
    for module in ("tests/test_soak.py", "tests/test_faults.py", "tests/test_daemon_jack.py",
                   "tests/test_view_window.py", "tests/test_sinks.py"):
        assert module not in fast and module in every, module
    # ... and the pure stages stay in it
    for module in ("tests/test_segment.py", "tests/test_ik.py", "tests/test_plan.py", "tests/test_tiers.py"):
        assert module in fast, module
    assert re.search(r"fast tier: \d+ realtime/slow tests not run", fast_out), fast_out[-500:]
    assert every == {f"tests/{p.name}" for p in TESTS.glob("test_*.py")}
