"""``DIR/manifest.jsonl``: one JSON object a line, one line per input
(docs/DATASET.md lists the fields).

During a run each finished input's record is appended and flushed as it
comes, after its outputs are in place, so a run stopped at any moment leaves
a manifest that is true: an input it names as ``ok`` has its outputs. At the
end the manifest is rewritten (atomically) with one line per input, the
latest. Reading takes the last line of each input and passes over a line
cut short by a crash.
"""
from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TextIO

from live.corpus.atomic import write_atomic

NAME = "manifest.jsonl"
OK, FAILED, SKIPPED = "ok", "failed", "skipped"
DONE = (OK, SKIPPED)          # a skipped input was done by an earlier run

Record = dict[str, Any]


def read_manifest(path: str | Path) -> dict[str, Record]:
    """The latest record of each input in the manifest at ``path`` (none if there is no file)."""
    records: dict[str, Record] = {}
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        return records
    for line in text.splitlines():
        try:
            record = json.loads(line)
        except ValueError:
            continue               # the last line of a run killed while writing it
        if isinstance(record, dict) and isinstance(record.get("input"), str):
            records[record["input"]] = record
    return records


def record_line(record: Record) -> str:
    return json.dumps(record, separators=(",", ":"), ensure_ascii=False) + "\n"


class Appender:
    """Appends records to the manifest, each a whole line, flushed."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.fh: TextIO | None = None

    def __enter__(self) -> Appender:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        cut = False
        with contextlib.suppress(FileNotFoundError), open(self.path, "rb") as old:
            if old.seek(0, 2):
                old.seek(-1, 2)
                cut = old.read(1) != b"\n"
        self.fh = open(self.path, "a", encoding="utf-8")
        if cut:                          # a line cut short ends here; the next starts anew
            self.fh.write("\n")
        return self

    def add(self, record: Record) -> None:
        assert self.fh is not None, "use Appender in a with block"
        self.fh.write(record_line(record))
        self.fh.flush()

    def __exit__(self, *exc: object) -> None:
        if self.fh is not None:
            self.fh.close()
            self.fh = None


def rewrite(path: str | Path, records: Iterable[Record]) -> None:
    """The manifest as exactly ``records``, replaced in one step."""
    write_atomic(path, "".join(record_line(r) for r in records))
