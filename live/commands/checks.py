"""Checks of what a command is given, made before any work starts.

Each is an argparse ``type=``, so a bad value is refused while the command line
is read, in one line naming the flag (argparse adds ``argument --flag:``), the
value and the cause:

- ``Setting(key)``: a value of the config key ``key`` within the bounds the
  config schema gives it, so ``--lookahead`` is bounded by ``live.lookahead_s``
  in every command that takes it;
- ``Bounded(lo, hi)``: a number that is no config setting (a repeat count);
- ``Numbers(item)``: a comma-separated list, each item checked by ``item``;
- ``Words(allowed)``: a comma-separated list of words out of ``allowed``;
- ``Name(key)``: a non-empty name (a port, a preset), as long as ``key`` allows;
- ``Size(width_key, height_key)``: ``WxH``, each side bounded by its setting;
- ``Endpoint()``: ``HOST:PORT``;
- ``OutputFile`` and ``OutputFolder``: where a command will write: the folder
  exists and is writable, and it is not a folder where a file is expected, or
  the reverse;
- ``InputFile``: a file to read (a text one must not be binary), ``MidiFile``
  (one, or ``demo``) and ``RigArg`` (a bundled rig's name, or a rig file);
- ``CorpusInput``: a batch's input, a folder, a file or a glob that matches.

The same path checks as functions (``output_file_problem`` and the like)
serve paths that come from elsewhere, a default or a setting
(``refuse_output``). ``start_work()`` marks, in every command, the line
between the checks and the work; live.commands.outputs writes what the work
made.
"""
from __future__ import annotations

import argparse
import functools
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from live.config.loader import check_value
from live.errors import ConfigError, UsageError

# A config or rig YAML is kilobytes: a bigger file is not one, and reading it
# whole to look for binary content would be slow.
MAX_TEXT_BYTES = 16 * 1024 * 1024
SHOWN_CHARS = 60      # of a value quoted back in a one-line refusal


def start_work() -> None:
    """The line between a command's checks and its work: when this is called
    every value has been checked and nothing long has started. It does
    nothing; tests stop a command here to probe its checks without its work."""


def shown(text: str) -> str:
    return repr(text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS] + "...")


def _literal(text: str) -> Any:
    """A number if the text is one (an int before a float), else the text.
    An integer past any float is infinite, so every bound refuses it."""
    try:
        number = int(text)
    except ValueError:
        pass
    else:
        return number if abs(number) <= sys.float_info.max else (math.inf if number > 0 else -math.inf)
    try:
        return float(text)
    except ValueError:
        return text


@dataclass(frozen=True, slots=True)
class Setting:
    """A value of the config key ``key``, checked by the config schema;
    ``words`` are extra values the flag takes as they are (``clock``)."""

    key: str
    words: tuple[str, ...] = ()

    def __call__(self, text: str) -> Any:
        if text in self.words:
            return text
        try:
            return check_value(self.key, _literal(text))
        except ConfigError as err:
            raise argparse.ArgumentTypeError(str(err)) from None


@dataclass(frozen=True, slots=True)
class Bounded:
    """A number in [lo, hi] that is no config setting."""

    lo: float
    hi: float
    integer: bool = False

    def __call__(self, text: str) -> float | int:
        kind = "an integer" if self.integer else "a number"
        refusal = argparse.ArgumentTypeError(
            f"{shown(text)}: must be {kind} in [{self.lo:g}, {self.hi:g}]")
        try:
            value = int(text) if self.integer else float(text)
        except ValueError:
            raise refusal from None
        if not self.lo <= value <= self.hi:   # NaN fails this too
            raise refusal
        return value


@dataclass(frozen=True, slots=True)
class Numbers:
    """A comma-separated list, each item checked by ``item``."""

    item: Callable[[str], Any]

    def __call__(self, text: str) -> list[Any]:
        parts = [p.strip() for p in text.split(",")]
        if not text.strip() or not all(parts):
            raise argparse.ArgumentTypeError(f"{shown(text)}: must be a comma-separated list")
        try:
            return [self.item(p) for p in parts]
        except argparse.ArgumentTypeError as err:
            raise argparse.ArgumentTypeError(f"in the list {shown(text)}: {err}") from None


@dataclass(frozen=True, slots=True)
class Words:
    """A comma-separated list of words out of ``allowed``: a tuple of them in
    the order of ``allowed``, each once."""

    allowed: tuple[str, ...]

    def __call__(self, text: str) -> tuple[str, ...]:
        parts = [p.strip().lower() for p in text.split(",")]
        if not text.strip() or not all(parts):
            raise argparse.ArgumentTypeError(
                f"{shown(text)}: must be a comma-separated list of {', '.join(self.allowed)}")
        unknown = [p for p in parts if p not in self.allowed]
        if unknown:
            raise argparse.ArgumentTypeError(
                f"{shown(unknown[0])}: not one of {', '.join(self.allowed)}")
        return tuple(w for w in self.allowed if w in parts)


@dataclass(frozen=True, slots=True)
class Name:
    """A non-empty name; with ``key``, also within what that setting allows."""

    key: str | None = None

    def __call__(self, text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError("an empty name")
        if self.key is not None:
            try:
                check_value(self.key, text)
            except ConfigError as err:
                raise argparse.ArgumentTypeError(str(err)) from None
        return text


@dataclass(frozen=True, slots=True)
class Size:
    """``WxH`` in pixels, each side bounded by its setting."""

    width_key: str
    height_key: str

    def __call__(self, text: str) -> tuple[int, int]:
        try:
            w, h = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{shown(text)}: must be WxH, like 1280x720") from None
        try:
            return check_value(self.width_key, w), check_value(self.height_key, h)
        except ConfigError as err:
            raise argparse.ArgumentTypeError(str(err)) from None


@dataclass(frozen=True, slots=True)
class Endpoint:
    """``HOST:PORT``, as the config's endpoints are read; with ``bare_port``,
    a PORT alone too (on 127.0.0.1)."""

    bare_port: bool = False

    def __call__(self, text: str) -> tuple[str, int]:
        from live.runtime.band import parse_endpoint  # not imported by commands without endpoints
        if self.bare_port and ":" not in text:
            text = ":" + text
        try:
            return parse_endpoint(text)
        except ConfigError as err:
            raise argparse.ArgumentTypeError(str(err)) from None


# --- paths ----------------------------------------------------------------------

def cause(err: OSError) -> str:
    """What the system said, without the errno and the path."""
    return err.strerror or str(err)


def _folder_problem(folder: Path) -> str | None:
    """Why files cannot be written into the existing folder ``folder``, or None."""
    if not folder.exists():
        return f"no folder {folder}"
    if not folder.is_dir():
        return f"{folder} is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"cannot write in the folder {folder}"
    return None


def _unusable(problem: Callable[..., str | None]) -> Callable[..., str | None]:
    """A path the system refuses outright (a name too long) is a problem too."""
    @functools.wraps(problem)
    def checked(path: Path, *args: Any) -> str | None:
        try:
            return problem(path, *args)
        except OSError as err:
            return f"unusable path ({cause(err)})"
    return checked


@_unusable
def output_file_problem(path: Path) -> str | None:
    """Why a file cannot be written at ``path``, or None."""
    if path.is_dir():
        return "is a folder, not a file"
    if path.exists() and not os.access(path, os.W_OK):
        return "is not writable"
    return _folder_problem(path.parent)


@_unusable
def output_folder_problem(path: Path) -> str | None:
    """Why files cannot be written into the folder ``path`` (made if it is
    missing and its parent is there), or None."""
    if path.exists():
        return "is a file, not a folder" if not path.is_dir() else _folder_problem(path)
    return _folder_problem(path.parent)


@_unusable
def folder_problem(path: Path) -> str | None:
    """Why files cannot be written into ``path``, a folder that must be there, or None."""
    return _folder_problem(path)


@_unusable
def input_file_problem(path: Path, what: str = "file", text: bool = False) -> str | None:
    """Why ``path`` cannot be read as a ``what`` (for ``text``: a UTF-8 text), or None."""
    if not path.exists():
        return f"no such {what}"
    if path.is_dir():
        return f"is a folder, not a {what}"
    try:
        with path.open("rb") as fh:
            data = fh.read(MAX_TEXT_BYTES + 1) if text else fh.read(1)
    except OSError as err:
        return f"cannot read ({cause(err)})"
    if not text:
        return None
    if len(data) > MAX_TEXT_BYTES:
        return f"not a {what} (over {MAX_TEXT_BYTES // 2**20} MB)"
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return f"not a {what} (binary)"
    return f"not a {what} (binary)" if b"\0" in data else None


def _path(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path")
    return Path(text)


@dataclass(frozen=True, slots=True)
class OutputFile:
    """A file the command will write."""

    def __call__(self, text: str) -> str:
        problem = output_file_problem(_path(text))
        if problem:
            raise argparse.ArgumentTypeError(f"{text}: {problem}")
        return text


@dataclass(frozen=True, slots=True)
class OutputFolder:
    """A folder the command will write files into."""

    def __call__(self, text: str) -> str:
        problem = output_folder_problem(_path(text))
        if problem:
            raise argparse.ArgumentTypeError(f"{text}: {problem}")
        return text


@dataclass(frozen=True, slots=True)
class InputFile:
    """A file to read; ``text``: one that must not be binary (a YAML file)."""

    what: str = "file"
    text: bool = False

    def __call__(self, text: str) -> str:
        problem = input_file_problem(_path(text), self.what, self.text)
        if problem:
            raise argparse.ArgumentTypeError(f"{text}: {problem}")
        return text


@dataclass(frozen=True, slots=True)
class MidiFile:
    """A MIDI file, or ``demo`` (the bundled piece). What is in it is read by
    the command before its work (``load_song``, ``read_midi``)."""

    def __call__(self, text: str) -> str:
        from live.midi.song import DEMO_NAME
        return text if text == DEMO_NAME else InputFile("MIDI file")(text)


@dataclass(frozen=True, slots=True)
class CorpusInput:
    """An input of ``batch``: a folder, a file (MIDI, or a list of paths) or a
    glob that matches something. What is in the files is each file's job to find."""

    def __call__(self, text: str) -> str:
        from live.corpus.inputs import input_problem
        problem = input_problem(str(_path(text)))
        if problem:
            raise argparse.ArgumentTypeError(f"{text}: {problem}")
        return text


@dataclass(frozen=True, slots=True)
class RigArg:
    """A bundled rig's name, or a rig file: YAML, or a VRM avatar (binary glTF);
    either is parsed by ``load_rig`` before the work."""

    def __call__(self, text: str) -> str:
        from live.body.rig import AVATAR_SUFFIXES, list_rigs
        if text in list_rigs():
            return text
        avatar = Path(text).suffix.lower() in AVATAR_SUFFIXES
        problem = input_file_problem(Path(text), "rig file", not avatar)
        named = not ("/" in text or "\\" in text or Path(text).suffix in (".yaml", ".yml") or avatar)
        if problem == "no such rig file" and named:
            raise argparse.ArgumentTypeError(
                f"unknown rig {shown(text)}: choose one of {', '.join(list_rigs())} "
                f"or give a path to a rig YAML file")
        if problem:
            raise argparse.ArgumentTypeError(f"{text}: {problem}")
        return text


def refuse_output(flag: str, path: str | Path, problem: str | None) -> None:
    """A one-line UsageError for an output path found wrong outside argparse
    (a default, a setting)."""
    if problem:
        raise UsageError(f"{flag} {path}: {problem}")
