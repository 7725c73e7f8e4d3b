"""Outputs written whole or not at all: each goes to a hidden temporary file
beside its place (``.NAME.partial-PID``), then ``os.replace`` puts it there in
one step. An interrupted write leaves at most a temporary file, removed on the
way out or by ``sweep`` at the next run; never a half-written output."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

PARTIAL = ".partial-"
_writing: list[Path] = []      # the temporary file being written in this process, if any


def partial_path(path: Path) -> Path:
    return path.with_name(f".{path.name}{PARTIAL}{os.getpid()}")


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """``data`` at ``path``, made whole before it gets the name (folders made as needed)."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = partial_path(path)
    _writing.append(temp)
    try:
        with open(temp, "wb") as fh:
            fh.write(raw)
        os.replace(temp, path)
    finally:
        _writing.remove(temp)
        with contextlib.suppress(FileNotFoundError):
            temp.unlink()


def abandon() -> None:
    """Remove the temporary file this process is writing (for a process about
    to end at once, from a signal handler)."""
    for temp in list(_writing):
        with contextlib.suppress(OSError):
            temp.unlink()


def sweep(folder: str | Path) -> int:
    """Remove the temporary files a killed run left under ``folder``; how many."""
    removed = 0
    for temp in Path(folder).rglob(f".*{PARTIAL}*"):
        with contextlib.suppress(OSError):
            temp.unlink()
            removed += 1
    return removed
