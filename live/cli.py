"""live-motion: make a character move to music, live.

Each sub-command lives in ``live/commands/<name>.py`` with ``add_arguments(parser)``
and ``run(args) -> int``; this module only dispatches. A refused argument and
an error of the package (``LiveMotionError``) are one line on stderr; the exit
code is 2 (or the error's ``exit_code``).
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import sys
from typing import NoReturn

from live.errors import LiveMotionError

# name -> one-line help; the module live.commands.<name> does the work.
COMMANDS: dict[str, str] = {
    "run": "follow live MIDI and drive an avatar (VMC / OSC / window)",
    "segment": "read a MIDI file and print its DP segmentation",
    "render": "render a MIDI file offline to BVH (and a plot, JSON, video)",
    "batch": "render a corpus of MIDI files to a motion data set (BVH, JSON, .npz)",
    "replay": "play a MIDI file into a MIDI port, paced in real time",
    "ports": "list MIDI input and output ports",
    "bench": "run a benchmark (segment, render, live, view)",
}


class Parser(argparse.ArgumentParser):
    """argparse, its refusals on one line (the usage is in ``--help``)."""

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(argv: list[str] | None = None, every: bool = True) -> argparse.ArgumentParser:
    """The parser; only the command named in ``argv`` is imported (scipy, pyglet,
    numba's kernels and the daemon cost a second to import, ``segment`` needs
    none of them). With no command named, ``every`` imports them all (their
    arguments complete); without it, only their names and help lines are there
    (``live-motion --help``)."""
    parser = Parser(prog="live-motion", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    words = [a for a in (argv if argv is not None else sys.argv[1:]) if not a.startswith("-")]
    chosen = words[0] if words and words[0] in COMMANDS else None
    for name, help_text in COMMANDS.items():
        if (chosen is not None and name != chosen) or (chosen is None and not every):
            sub.add_parser(name, help=help_text)
            continue
        try:
            module = importlib.import_module(f"live.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"live.commands.{name}":
                raise
            continue  # not built yet
        command = sub.add_parser(name, help=help_text, description=(module.__doc__ or help_text))
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(argv, every=False)
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:     # a refused argument (its one line is out) or --help
        return done.code if isinstance(done.code, int) else 2
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args._run(args) or 0)
    except LiveMotionError as err:
        print(f"live-motion: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())


def entry() -> NoReturn:
    """The ``live-motion`` command and ``python -m live``: :func:`main`, then
    the process ends at once. Every command has closed its ports, threads,
    pools and files when ``main`` returns; what finalizing the interpreter
    would add is tearing down the heap of numba, scipy and the rest, 0.6-1 s
    after a show on this machine (twice that under load), in which a stopped
    show's process would still be there for whoever waits on it."""
    code = main()
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):   # a closed pipe: nothing can reach it
            stream.flush()
    os._exit(code)
