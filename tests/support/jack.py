"""A private JACK dummy server for tests (jackd2's ``jackd``; tests/setup.sh installs it).

    with JackServer() as server:          # jackd -n NAME --no-realtime -d dummy -r 48000 -p 256
        os.environ["JACK_DEFAULT_SERVER"] = server.name

``JackServer(realtime=True)`` runs it with real-time priority instead (its
clients' process threads get it too), where the machine allows it: a loaded
machine then cannot make it miss cycles, as it does a server without.

The server gets a unique name, so tests never touch a user's JACK or another
test run's; it is stopped by its PID (SIGTERM, then SIGKILL), never by name,
and the kernel kills it if the test process dies without stopping it.
"""
from __future__ import annotations

import contextlib
import ctypes
import fcntl
import os
import shutil
import signal
import subprocess
import tempfile
import time
import uuid
from pathlib import Path

SAMPLE_RATE = 48000
PERIOD = 256
START_ATTEMPTS = 2


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL it when the test process dies, even by
    a crash that skips every finalizer (Linux ``PR_SET_PDEATHSIG``)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1


class JackUnavailable(RuntimeError):
    """jackd is not installed (tests/setup.sh installs it)."""


class JackServer:
    def __init__(self, name: str | None = None, timeout: float = 10.0, realtime: bool = False) -> None:
        self.name = name or f"lmtest-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        self.timeout = timeout
        self.realtime = realtime
        self.proc: subprocess.Popen[bytes] | None = None
        self.log_path = Path(tempfile.gettempdir()) / f"{self.name}.log"

    def start(self) -> JackServer:
        if shutil.which("jackd") is None or shutil.which("jack_wait") is None:
            raise JackUnavailable("jackd / jack_wait not found: run tests/setup.sh (Debian: jackd2)")
        # JACK servers share one registry in /dev/shm: two starting at the same
        # moment (parallel test workers) can make one fail, so starts take turns
        # across processes, and a start that failed is tried once more
        with open(Path(tempfile.gettempdir()) / "lmtest-jack-start.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                for attempt in range(START_ATTEMPTS):
                    try:
                        return self._start_once()
                    except RuntimeError:
                        if attempt == START_ATTEMPTS - 1:
                            raise
                        time.sleep(0.5)
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)
        raise AssertionError("unreachable")

    def _start_once(self) -> JackServer:
        env = {**os.environ, "JACK_NO_AUDIO_RESERVATION": "1"}
        with open(self.log_path, "wb") as log:
            self.proc = subprocess.Popen(
                ["jackd", "-n", self.name, "--realtime" if self.realtime else "--no-realtime",
                 "-d", "dummy",
                 "-r", str(SAMPLE_RATE), "-p", str(PERIOD)],
                stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                env=env, start_new_session=True,
                preexec_fn=_die_with_parent if os.uname().sysname == "Linux" else None)
        wait = subprocess.run(
            ["jack_wait", "-w", "-t", str(int(self.timeout))],
            env={**os.environ, "JACK_DEFAULT_SERVER": self.name},
            capture_output=True, timeout=self.timeout + 5)
        if wait.returncode != 0 or self.proc.poll() is not None:
            self.stop()
            raise RuntimeError(f"JACK server {self.name} did not start: {self.log_tail()}")
        return self

    def stop(self) -> None:
        proc, self.proc = self.proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)

    def log_tail(self, lines: int = 5) -> str:
        try:
            text = self.log_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            return "(no log)"
        return " | ".join(text[-lines:])

    def xruns(self) -> int:
        """XRun reports in the server's log so far (a loaded machine running
        jackd without real-time priority misses cycles, and JACK then drops MIDI)."""
        try:
            return self.log_path.read_text(errors="replace").count("XRun")
        except OSError:
            return 0

    @property
    def period_s(self) -> float:
        return PERIOD / SAMPLE_RATE

    def __enter__(self) -> JackServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def wait_until(predicate, timeout: float = 2.0, step: float = 0.01) -> bool:
    """Poll ``predicate`` until true or ``timeout`` (for port lists settling)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(step)
    return bool(predicate())
