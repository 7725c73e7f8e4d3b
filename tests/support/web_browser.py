"""Debian's headless Chromium driven over the DevTools protocol (a WebSocket,
through the ``websockets`` client): open a page, evaluate JavaScript in it,
take a screenshot with alpha, kill it. Flags as tests/test_three_vrm.py
launches it (SwiftShader WebGL, a fresh profile each time)."""
from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import signal
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

from websockets.sync.client import connect


def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    assert path, "chromium is missing: run tests/setup.sh"
    return path


class Browser:
    def __init__(self, url: str, profile: Path, size: tuple[int, int] = (640, 480)) -> None:
        profile.mkdir(parents=True, exist_ok=True)
        self.log = open(profile.parent / f"{profile.name}.log", "w")  # noqa: SIM115 - closed in close()
        self.proc = subprocess.Popen(
            [chromium(), "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
             "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
             f"--window-size={size[0]},{size[1]}", f"--user-data-dir={profile}",
             "--remote-debugging-port=0", url],
            stdout=subprocess.DEVNULL, stderr=self.log, start_new_session=True)
        active = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 60.0
        while not (active.is_file() and active.read_text().strip()):
            assert time.monotonic() < deadline and self.proc.poll() is None, "chromium did not start"
            time.sleep(0.1)
        port = int(active.read_text().split()[0])
        target = None
        while target is None:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            target = pages[0]["webSocketDebuggerUrl"] if pages else None
            if target is None:
                assert time.monotonic() < deadline, "chromium opened no page"
                time.sleep(0.1)
        # entered as a context manager, as websockets (17.1 on) asks of its sync
        # connect(): called bare it warns (DeprecationWarning); closed in close()
        self._cdp_stack = contextlib.ExitStack()
        self.cdp = self._cdp_stack.enter_context(connect(target, max_size=None, open_timeout=30))
        self._id = 0

    def call(self, method: str, **params: Any) -> dict:
        self._id += 1
        self.cdp.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.cdp.recv(timeout=60))
            if reply.get("id") == self._id:
                assert "error" not in reply, reply["error"]
                return reply["result"]

    def eval(self, expression: str) -> Any:
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def wait(self, expression: str, timeout: float) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            value = self.eval(expression)
            if value:
                return value
            errors = self.eval("window.liveMotion ? window.liveMotion.errors : []")
            assert not errors, f"the page failed: {errors}"
            assert time.monotonic() < deadline, f"timed out waiting for {expression}"
            time.sleep(0.2)

    def screenshot(self) -> bytes:
        """A PNG of the page with its alpha: the page's own background is
        made transparent, as OBS's Browser Source does."""
        self.call("Emulation.setDefaultBackgroundColorOverride",
                  color={"r": 0, "g": 0, "b": 0, "a": 0})
        data = self.call("Page.captureScreenshot", format="png")["data"]
        return base64.b64decode(data)

    def kill(self) -> None:
        """Gone at once, as a crashed tab or a closed OBS source."""
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(10)

    def close(self) -> None:
        with contextlib.suppress(Exception):     # the browser may be gone already
            self._cdp_stack.close()
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self.log.close()
