"""A script run twice in subprocesses, its kernels compiled and as the plain
Python they are written in (``NUMBA_DISABLE_JIT=1``), for the
tests/test_kernels_*.py modules: each writes its arrays to the .npz path it
is given as its first argument."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent.parent


def run_script(script: str, tmp_path: Path, disable_jit: bool, *args: str,
               timeout: float = 900) -> dict[str, np.ndarray]:
    """The arrays ``script`` saves, run with its kernels compiled or not."""
    path = tmp_path / "script.py"
    path.write_text(script)
    out = tmp_path / f"jit{int(not disable_jit)}.npz"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    subprocess.run([sys.executable, str(path), str(out), *args], cwd=ROOT, env=env, check=True,
                   timeout=timeout)
    with np.load(out) as data:
        return dict(data)
