"""Writing a command's outputs when its work is done, so that a write that
fails then (a full disk, a folder removed during a show) loses nothing: the
data is kept where it can be recovered and the failure is one line
(``OutputError``, a non-zero exit). The paths were checked up front by
``live.commands.checks``; this is for what changes during the work."""
from __future__ import annotations

import json
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from live.commands.checks import cause
from live.errors import OutputError


def keep_aside(data: bytes, suffix: str) -> str:
    """``data`` in a new file of the temporary folder; its path, or why not."""
    try:
        fd, kept = tempfile.mkstemp(prefix="live-motion-", suffix=suffix)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
    except OSError as err:
        return f"it could not be kept either ({cause(err)})"
    return f"kept in {kept}"


def save(flag: str, path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path``; if that fails, keep it in a temporary file
    and raise one OutputError naming the flag, the path, the cause and where
    the data is."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        Path(path).write_bytes(raw)
    except OSError as err:
        kept = keep_aside(raw, Path(path).suffix)
        raise OutputError(f"{flag} {path}: cannot write ({cause(err)}); {kept}") from None


def save_or_print(flag: str, path: str | Path, write: Callable[[str | Path, Any], None],
                  doc: Any) -> None:
    """``write(path, doc)``; if that fails, ``doc`` as one JSON line on stderr
    (figures are small, and stderr is what a failed run surely still has),
    then one OutputError."""
    try:
        write(path, doc)
    except OSError as err:
        print(json.dumps(doc, default=str), file=sys.stderr, flush=True)
        raise OutputError(f"{flag} {path}: cannot write ({cause(err)}); "
                          "the figures are the JSON line above") from None


def save_all(writes: Sequence[tuple[str, str | Path, Callable[[], str | bytes]]]
             ) -> tuple[list[str], list[str]]:
    """Each (flag, path, make-the-data) saved in turn, one failing not
    stopping the others: the paths written, and a one-line message for each
    that failed (its data kept aside)."""
    wrote, failed = [], []
    for flag, path, make in writes:
        try:
            save(flag, path, make())
            wrote.append(str(path))
        except OutputError as err:
            failed.append(str(err))
    return wrote, failed
