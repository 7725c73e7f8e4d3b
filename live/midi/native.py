"""The native layer under mido (python-rtmidi, libjack, alsa-lib): what it
raises, in one line, and its noise on file descriptor 2.

Failures of the native layer (no JACK server, no ``/dev/snd/seq``) become one
line: libjack and alsa-lib print to file descriptor 2 from C, so that
descriptor is pointed at ``/dev/null`` while a client is created.
"""
from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator

import rtmidi

# What the native layer raises: python-rtmidi's family, and mido's OSError /
# ValueError wrappers around it.
NATIVE_ERRORS: tuple[type[BaseException], ...] = (rtmidi.RtMidiError, RuntimeError, OSError, ValueError)

_fd_lock = threading.Lock()


@contextlib.contextmanager
def quiet_native_stderr() -> Iterator[None]:
    """Silence C-level writes to fd 2 (libjack / alsa-lib noise) for a moment."""
    with _fd_lock:
        try:
            saved = os.dup(2)
        except OSError:  # no fd 2 at all: nothing to silence
            yield
            return
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, 2)
            finally:
                os.close(devnull)
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def one_line(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text.rstrip(".")
