"""The exception family: each also inherits the built-in it refines, so callers
may catch either (python-rtmidi's ``InvalidPortError(RtMidiError, ValueError)``)."""
from __future__ import annotations


class LiveMotionError(Exception):
    """Base of every error this package raises on purpose.

    ``str(err)`` is a complete one-line message fit to show a user as is;
    the CLI exits with ``exit_code``.
    """

    exit_code = 2


class MidiFileError(LiveMotionError, ValueError):
    """A MIDI file that cannot be read; the message names the file and the cause."""

    def __init__(self, path: str, cause: str) -> None:
        self.path = path
        self.cause = cause
        super().__init__(f"{path}: {cause}")


class ConfigError(LiveMotionError, ValueError):
    """A configuration value that is unknown, of the wrong type or out of bounds."""


class RigError(LiveMotionError, ValueError):
    """A rig file that is missing, malformed or not an LOA1 skeleton."""


class PortError(LiveMotionError, OSError):
    """A MIDI or network port that cannot be opened."""


class UsageError(LiveMotionError, ValueError):
    """A value or path given to a command that it refuses before doing any work."""


class OutputError(LiveMotionError, OSError):
    """An output that could not be written when the work was done; the message
    says where its data was kept instead."""

    exit_code = 1      # the work ran: not a usage error
