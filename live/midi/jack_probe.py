"""The JACK server, probed without a JACK client of this process where it
can be: its socket (``jack_server_token``) and ``jack_lsp`` in a child process
(is a server there, its ports, the port a client just registered, a port
whose server died)."""
from __future__ import annotations

import os
import random
import shutil
import subprocess
import threading
import time

import rtmidi

from live.midi.native import NATIVE_ERRORS, quiet_native_stderr


def jack_server_name() -> str:
    return os.environ.get("JACK_DEFAULT_SERVER") or "default"


def jack_server_token() -> tuple[int, int] | None:
    """Identity of the running JACK2 server (its socket's inode and change
    time), None where there is none to see (no server, or PipeWire's JACK,
    which has no such socket). A restarted server has a new token: cheaper to
    watch than any listing, which needs a JACK client."""
    uid = os.getuid() if hasattr(os, "getuid") else 0
    try:
        st = os.stat(f"/dev/shm/jack_{jack_server_name()}_{uid}_0")
    except OSError:
        return None
    return st.st_ino, st.st_ctime_ns


def jack_available() -> bool:
    """True when a JACK server runs. Asked of ``jack_lsp`` in a child process
    when it is installed: only its "server is not running" (``NOT_RUNNING``,
    which it says at once when nothing listens on the server's socket) means
    no server. A probe that got no answer at all (retried, and still timed out
    or collided in jackd) was answered by a live server too busy to finish:
    a daemon on a loaded machine that took that for "no server" quit its
    start-up with its virtual input already open, and a test connecting to
    that input found it gone (tests/test_ports.py, tests/test_faults.py). The open that follows
    tells for certain, in one line, if the server is not usable. Without
    jack_lsp, probed with a client that never starts a server (RtMidi opens
    with JackNoStartServer), with fd 2 silenced. No socket-path guess, so
    PipeWire's JACK counts too."""
    if shutil.which("jack_lsp") is not None:
        out, said_not_running = _jack_lsp_answer()
        return out is not None or not said_not_running
    try:
        with quiet_native_stderr():
            probe = rtmidi.MidiIn(rtapi=rtmidi.API_UNIX_JACK)
            probe.get_port_count()
            probe.delete()
    except NATIVE_ERRORS:
        return False
    return True


_jack_lost = threading.Event()   # this process has seen a JACK server go away


def jack_server_lost() -> None:
    """Note that a JACK server went away (or may have): from now on a port is
    checked for a dead server before it is closed (see ``jack_port_orphaned``)."""
    _jack_lost.set()


NOT_RUNNING = "server is not running"   # what jack_lsp says when no server answers
LSP_RETRY_S = 0.05                      # the first retry's wait; doubled each time
LSP_TIMEOUT_S = 1.0                     # the first attempt's time to answer; doubled twice
LSP_ATTEMPTS = 5


def _jack_lsp(*flags: str, timeout: float | None = None, attempts: int = LSP_ATTEMPTS) -> str | None:
    """What ``jack_lsp`` prints, None when the server does not answer (or
    jack_lsp is not installed); see ``_jack_lsp_answer``."""
    return _jack_lsp_answer(*flags, timeout=timeout, attempts=attempts)[0]


def _jack_lsp_answer(*flags: str, timeout: float | None = None,
                     attempts: int = LSP_ATTEMPTS) -> tuple[str | None, bool]:
    """What ``jack_lsp`` prints (None if nothing), and whether it said the
    server is not running. That (``NOT_RUNNING``) is final at once. Any other
    failure is retried: two ``jack_lsp`` at once (the daemon's watch and a
    DAW's, or a test's) can collide in jackd, and on a loaded machine jackd
    gives up on a ``jack_lsp`` too slow to answer its notification
    ("NotifyAddClient new_client fails name = lsp") or one hangs; none of
    that is a dead server. Each retry waits a little longer and at a random
    offset, so two pollers fall out of step, and a slow answer gets twice the
    time (``LSP_TIMEOUT_S`` the first)."""
    if shutil.which("jack_lsp") is None:
        return None, False
    timeout = LSP_TIMEOUT_S if timeout is None else timeout
    said_not_running = False
    for attempt in range(attempts):
        if attempt:
            time.sleep(LSP_RETRY_S * 2 ** (attempt - 1) * (0.5 + random.random()))
        try:
            done = subprocess.run(["jack_lsp", *flags], capture_output=True, text=True,
                                  timeout=timeout * 2 ** min(attempt, 2))
        except (OSError, subprocess.TimeoutExpired):
            continue
        if done.returncode == 0:
            return done.stdout, False
        if NOT_RUNNING in done.stdout + done.stderr:
            said_not_running = True
            break
    jack_server_lost()
    return None, said_not_running


def jack_port_names(timeout: float | None = None) -> set[str] | None:
    """The JACK server's port names (every port, audio ones too), asked of
    ``jack_lsp`` in a child process: rtmidi's own listing creates a JACK client
    while holding the GIL (tens of ms), which would stall the daemon's frame
    clock every time a port is looked for. None when the server does not answer."""
    out = _jack_lsp(timeout=timeout)
    if out is None:
        return None
    return {line.strip() for line in out.splitlines() if line.strip()}


def jack_midi_ports(timeout: float | None = None) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """JACK's MIDI ports as rtmidi lists them (inputs: ports we can read, i.e.
    JACK outputs; outputs: ports we can write to), asked of ``jack_lsp -p -t``
    in a child process. Through mido and rtmidi a listing creates four JACK
    clients, each holding the GIL for 25-70 ms on a loaded machine (python-rtmidi
    never releases it), so a daemon reopening a port while its frame clock runs
    stalled the frames again and again (tests/test_faults.py). None when
    jack_lsp is missing or fails: rtmidi's listing is the fallback."""
    out = _jack_lsp("-p", "-t", timeout=timeout)
    if out is None:
        return None
    ports: list[list] = []                        # [name, flags, type], in JACK's order
    for line in out.splitlines():
        if not line.strip():
            continue
        if not line[0].isspace():
            ports.append([line.strip(), set(), ""])
        elif ports and line.strip().startswith("properties:"):
            ports[-1][1] = {f.strip() for f in line.split(":", 1)[1].split(",") if f.strip()}
        elif ports:
            ports[-1][2] = line.strip()
    midi = [(name, flags) for name, flags, kind in ports if kind.endswith("raw midi")]
    return (tuple(n for n, flags in midi if "output" in flags),
            tuple(n for n, flags in midi if "input" in flags))


def own_port(before: set[str] | None) -> str | None:
    """The port a client just registered on JACK: the one name jack_lsp lists
    now that it did not before (None if that is not clear)."""
    if before is None:
        return None
    fresh = (jack_port_names() or set()) - before
    return fresh.pop() if len(fresh) == 1 else None


def jack_port_orphaned(api: str, own: str | None, server: tuple[int, int] | None) -> bool:
    """A JACK port whose server died (restarted, or gone with its socket).

    JACK2's server socket tells without a client (``jack_server_token``): a
    port is orphaned when the server it was opened on is no longer the one
    there. (A server killed with SIGKILL leaves its socket behind, so one that
    is simply down passes for alive until a new one starts; closing then costs
    time, never a crash, as no client of a new server exists yet.) Without a
    token (PipeWire's JACK) ask ``jack_lsp`` for the port, but only once this
    process has seen a server go away (``jack_server_lost``): the jack_lsp
    client joining the graph while another client of this process closes lost
    MIDI arriving at a third (tests/test_daemon_jack.py's thru test)."""
    if api != "jack":
        return False
    if server is not None:
        return jack_server_token() != server
    if own is None or not _jack_lost.is_set() or shutil.which("jack_lsp") is None:
        return False
    names = jack_port_names()
    return names is None or own not in names
