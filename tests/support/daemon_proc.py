"""Run the real daemon (`python -m live run ...`) as a subprocess for tests."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from live.midi.apis import list_ports

STOP_S = 1.0            # the promise: from the signal to every port closed (the daemon's own stop_s)
TEARDOWN_MARGIN_S = 1.5  # the process gone after that (live.cli.entry skips the teardown; load delays it)


class DaemonProcess:
    def __init__(self, *args: str, tmp_path: Path, env: dict | None = None) -> None:
        self.stats_path = tmp_path / f"stats-{time.monotonic_ns()}.json"
        self.stderr_path = tmp_path / f"stderr-{time.monotonic_ns()}.txt"
        self.args = [sys.executable, "-m", "live", "run", "--headless",
                     "--stats-json", str(self.stats_path), *args]
        self.env = {**os.environ, **(env or {})}
        self.proc: subprocess.Popen | None = None

    def start(self) -> DaemonProcess:
        self._err = open(self.stderr_path, "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(self.args, stdout=subprocess.DEVNULL, stderr=self._err,
                                     env=self.env)
        return self

    def wait_for_port(self, fragment: str, timeout: float = 15.0) -> str:
        """The full name of the daemon's virtual input, once JACK lists it."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, f"daemon exited: {self.stderr()}"
            _, outputs = list_ports("jack")
            hits = [n for n in outputs if fragment in n]
            if hits:
                return hits[0]
            time.sleep(0.1)
        raise AssertionError(f"virtual port {fragment!r} never appeared: {self.stderr()}")

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 10.0) -> float:
        """Signal the daemon; return how long it took to exit."""
        t0 = time.monotonic()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
            raise AssertionError(f"daemon ignored signal {sig}: {self.stderr()}") from None
        finally:
            self._err.close()
        return time.monotonic() - t0

    def wait(self, timeout: float) -> int:
        try:
            return self.proc.wait(timeout)
        finally:
            self._err.close()

    def stderr(self) -> str:
        try:
            return self.stderr_path.read_text()
        except OSError:
            return ""

    def stats(self) -> dict:
        return json.loads(self.stats_path.read_text())


def stopped_in_time(daemon: DaemonProcess, exit_s: float) -> bool:
    """The daemon closed everything within STOP_S of the signal (by its own
    clock, in its stats) and its process ended within the teardown margin."""
    stop_s = daemon.stats().get("stop_s")
    assert stop_s is not None, "the daemon's stats say nothing of its stop"
    return stop_s < STOP_S and exit_s < STOP_S + TEARDOWN_MARGIN_S
