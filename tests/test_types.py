"""The package passes its own type check (pyproject's [tool.mypy]: the whole of
``live``, the pure stages strictly), and every ``type: ignore`` left says why."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# the default cache dir, named so a stray MYPY_CACHE_DIR cannot send a run cold
# (.gitignore covers it; warm, a run takes seconds instead of a minute)
CACHE = ROOT / ".mypy_cache"
# an ignore names its error code, then a comment of its own gives the reason
IGNORE = re.compile(r"#\s*type:\s*ignore\b(?P<rest>.*)$")
REASONED = re.compile(r"^\[[a-z-]+(,\s*[a-z-]+)*\]\s+#\s*\S")


def test_mypy_finds_nothing():
    done = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", str(CACHE)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]


def test_every_ignore_names_its_code_and_reason():
    bare = []
    for path in sorted((ROOT / "live").rglob("*.py")):
        name = path.relative_to(ROOT).as_posix()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            found = IGNORE.search(line)
            if found and not REASONED.match(found["rest"].strip()):
                bare.append(f"{name}:{number}: {line.strip()}")
    assert not bare, "\n".join(bare)
