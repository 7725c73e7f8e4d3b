"""Commands that need no kernel never import numba (live/jit.py): its import
and the kernels' cache loads cost a second, which ``ports``, ``--help`` and
``segment`` do not pay. The commands that do need them do import them."""
from __future__ import annotations

import subprocess
import sys

import pytest

_RUN = """
import contextlib, io, sys
from live.cli import main
sys.argv = ["live-motion", *sys.argv[1:]]
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main(sys.argv[1:])
print(code, "numba" in sys.modules)
"""


def _imports_numba(*words: str) -> tuple[int, bool]:
    done = subprocess.run([sys.executable, "-c", _RUN, *words], capture_output=True, text=True,
                          check=True, timeout=120)
    code, imported = done.stdout.split()
    return int(code), imported == "True"


@pytest.mark.parametrize("words", [("--help",), (), ("ports",), ("segment", "demo"),
                                   ("segment", "--help"), ("replay", "--help")])
def test_commands_without_kernels_do_not_import_numba(words: tuple[str, ...]) -> None:
    code, imported = _imports_numba(*words)
    assert not imported, words
    assert code in (0, 2), (words, code)


def test_a_render_does_import_the_kernels() -> None:
    assert _imports_numba("render", "--help") == (0, True)
