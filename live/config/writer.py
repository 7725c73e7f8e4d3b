"""config.yaml's typed sections written from their records
(``live.config.sections``): ``python -m live.config.writer --write`` rewrites
them in place, ``--check`` says whether the file is current
(tests/test_config.py runs it)."""
from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import MISSING
from pathlib import Path
from typing import Any

import yaml

from live.config.loader import default_config_path
from live.config.sections import SECTIONS, Section, section_fields

COMMENT_COLUMN = 28  # where config.yaml's comments start, unless the value is longer


def yaml_value(value: Any) -> str:
    """One default as config.yaml writes it; refused unless YAML reads it back."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float)):
        text = repr(value)
    elif isinstance(value, tuple):
        text = "[" + ", ".join(yaml_value(v) for v in value) + "]"
    elif isinstance(value, str):
        plain = value != "" and "#" not in value and yaml.safe_load(value) == value
        text = value if plain else json.dumps(value)
    else:
        raise TypeError(f"no YAML form for {value!r}")
    back = yaml.safe_load(text)
    if (tuple(back) if isinstance(back, list) else back) != value:
        raise ValueError(f"{value!r} would read back from YAML as {back!r}")
    return text


def section_text(cls: type[Section]) -> str:
    """A section's block of config.yaml: its name, then a commented line a key."""
    entries = []
    for f in section_fields(cls):
        if f.default is MISSING or "\n" in f.metadata["doc"]:
            raise ValueError(f"{cls.name}.{f.name} needs a default and a one-line comment")
        entries.append((f"  {f.name}: {yaml_value(f.default)}", f.metadata["doc"]))
    # values too long for the column share one further along, two spaces past the longest
    long = [len(entry) + 2 for entry, _ in entries if len(entry) + 2 > COMMENT_COLUMN]
    lines = [f"{cls.name}:"]
    for entry, doc in entries:
        column = COMMENT_COLUMN if len(entry) + 2 <= COMMENT_COLUMN else max(long)
        lines.append(f"{entry.ljust(column)}# {doc}")
    return "\n".join(lines) + "\n"


_TOP_KEY = re.compile(r"^([A-Za-z_]\w*):")


def _blocks(text: str) -> list[tuple[str | None, str]]:
    """config.yaml cut into (top-level key or None, text) pieces: a key's piece
    runs from its line to the next line at column 0 (blank lines after it and
    the comments above the next key are separate pieces)."""
    pieces: list[tuple[str | None, list[str]]] = []
    for line in text.splitlines(keepends=True):
        match = _TOP_KEY.match(line)
        if match:
            pieces.append((match.group(1), [line]))
        elif pieces and (line.startswith((" ", "\t")) or pieces[-1][0] is None):
            pieces[-1][1].append(line)
        else:
            pieces.append((None, [line]))
    return [(key, "".join(lines)) for key, lines in pieces]


def top_level_keys(text: str) -> list[str]:
    return [key for key, _ in _blocks(text) if key is not None]


def render_config(text: str) -> str:
    """``text`` (a config.yaml) with every section's block written from its
    record; a section the file lacks goes in after the one before it."""
    generated = {cls.name: section_text(cls) for cls in SECTIONS}
    pieces = [(key, generated.get(key, body) if key else body) for key, body in _blocks(text)]
    present = {key for key, _ in pieces}
    for k, cls in enumerate(SECTIONS):
        if cls.name in present:
            continue
        at = len(pieces)
        if k > 0:
            at = next(i for i, (key, _) in enumerate(pieces) if key == SECTIONS[k - 1].name) + 1
        pieces[at:at] = [(None, "\n"), (cls.name, generated[cls.name])]
        present.add(cls.name)
    return "".join(body for _, body in pieces)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m live.config.writer",
        description="Write config.yaml's sections from live/config/sections.py.")
    parser.add_argument("path", nargs="?", type=Path, default=None,
                        help="the file (default: the shipped config.yaml)")
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--write", action="store_true", help="rewrite the file in place")
    action.add_argument("--check", action="store_true",
                        help="exit 1 if the file differs from what would be written")
    args = parser.parse_args(argv)
    path = args.path or default_config_path()
    text = path.read_text(encoding="utf-8")
    rendered = render_config(text)
    if args.write:
        if rendered != text:
            path.write_text(rendered, encoding="utf-8")
        return 0
    if args.check:
        if rendered != text:
            print(f"{path}: differs from live/config/sections.py "
                  "(python -m live.config.writer --write)", file=sys.stderr)
            return 1
        return 0
    sys.stdout.write(rendered)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
