"""What a batch reads: each INPUT (a folder, searched for MIDI files at any
depth; a glob; a list file of paths, one a line; or a file) turned into
sources, each with the path its outputs take under the output folder.

The outputs mirror the tree of the inputs below the folder they share: for
``batch lmd/a lmd/b --out DIR``, ``lmd/a/x.mid`` goes to ``DIR/a/x.*``.
"""
from __future__ import annotations

import glob
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

MIDI_SUFFIXES = frozenset({".mid", ".midi", ".kar", ".smf", ".rmi"})
LIST_SUFFIXES = frozenset({".txt", ".lst", ".list"})
GLOB_CHARS = frozenset("*?[")


@dataclass(frozen=True, slots=True)
class Source:
    input: str                  # the path as the inputs give it: the manifest's key
    stem: PurePosixPath         # its outputs' path under the output folder, without a suffix


def is_glob(text: str) -> bool:
    return any(c in GLOB_CHARS for c in text)


def is_list_file(path: Path) -> bool:
    return path.suffix.lower() in LIST_SUFFIXES and path.is_file()


def input_problem(text: str) -> str | None:
    """Why ``text`` is no INPUT, or None (what is in the files is the job's to find)."""
    try:
        return _input_problem(text)
    except OSError as err:          # a name too long, a loop of links
        return f"unusable path ({err.strerror or err})"


def _input_problem(text: str) -> str | None:
    if is_glob(text):
        return None if glob.glob(text, recursive=True) else "the pattern matches no file"
    path = Path(text)
    if not path.exists():
        return "no such file or folder"
    if path.is_file() and not os.access(path, os.R_OK):
        return "cannot read the file"
    return None


def _midi_below(folder: Path, skip: Path | None) -> list[Path]:
    found: list[Path] = []
    for top, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if skip is None or os.path.abspath(Path(top, d)) != str(skip))
        found.extend(Path(top, f) for f in sorted(files) if Path(f).suffix.lower() in MIDI_SUFFIXES)
    return found


def _list_entries(path: Path) -> list[Path]:
    """The paths of a list file: one a line, ``#`` comments and blank lines
    left out, a relative path taken from the list file's folder."""
    entries = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            entry = Path(line)
            entries.append(entry if entry.is_absolute() else path.parent / entry)
    return entries


def _expand(text: str, skip: Path | None) -> tuple[list[Path], list[Path]]:
    """(the files an INPUT names, the folders its files are mirrored from)."""
    if is_glob(text):
        matches = [Path(m) for m in sorted(glob.glob(text, recursive=True))]
        files = [f for m in matches for f in (_midi_below(m, skip) if m.is_dir() else [m])]
        parts = Path(text).parts
        stop = next(i for i, part in enumerate(parts) if is_glob(part))
        return files, [Path(*parts[:stop]) if stop else Path(".")]
    path = Path(text)
    if path.is_dir():
        return _midi_below(path, skip), [path]
    if is_list_file(path):
        entries = _list_entries(path)
        return entries, [e.parent for e in entries] or [path.parent]
    return [path], [path.parent]


def discover(inputs: Sequence[str], out: str | Path | None = None) -> list[Source]:
    """Every source of ``inputs`` in order, each file once; files under
    ``out`` (an output folder inside an input) are left out."""
    skip = Path(os.path.abspath(out)) if out is not None else None
    files: list[Path] = []
    roots: list[str] = []
    for text in inputs:
        found, bases = _expand(text, skip)
        files.extend(found)
        roots.extend(os.path.abspath(b) for b in bases)
    if not files:
        return []
    root = os.path.commonpath(roots + [os.path.dirname(os.path.abspath(f)) for f in files])
    return list(_sources(files, root))


def _sources(files: Iterable[Path], root: str) -> Iterable[Source]:
    seen: set[str] = set()
    for file in files:
        absolute = os.path.abspath(file)
        if absolute in seen:
            continue
        seen.add(absolute)
        rel = PurePosixPath(Path(os.path.relpath(absolute, root)).as_posix())
        yield Source(str(file), rel.with_suffix("") if rel.suffix else rel)
