"""What ``bench live`` stands on, outside the package's own pipeline: a private
JACK dummy server, child processes that die with the bench, CPU time read from
``/proc``, and UDP receivers that stamp every datagram on arrival.

    with JackDummy() as jack:                  # jackd -n NAME --no-realtime -d dummy ...
        env = {"JACK_DEFAULT_SERVER": jack.name}
    proc = spawn([...], env, log_path)         # SIGKILLed by the kernel if the bench dies
    cpu_seconds(pid) -> float                  # utime + stime of every thread
    with UdpCapture(n) as cap:                 # n sockets on 127.0.0.1, one thread
        cap.ports; cap.datagrams -> [(t, socket index, bytes)]

Arrival stamps are the kernel's (``SO_TIMESTAMPNS``, taken when loopback hands
the datagram to the socket, so the receiver thread's own scheduling adds
nothing), moved onto ``time.perf_counter``; where the kernel gives none the
thread stamps on return from ``recvmsg``. These mirror tests/support/jack.py and
tests/support/oscwire.py, which the package must not import.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import selectors
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from pathlib import Path

from live.errors import LiveMotionError

SAMPLE_RATE = 48000
PERIOD = 256
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)    # Linux; Python does not export it
_TIMESPEC = struct.Struct("@qq")
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


class BenchError(LiveMotionError, RuntimeError):
    """The benchmark cannot run here (no jackd, a child that would not start)."""


def _libc_prctl() -> Callable[..., int] | None:
    """libc's prctl, or None where there is none."""
    with contextlib.suppress(OSError, AttributeError):
        return ctypes.CDLL(None, use_errno=True).prctl
    return None


# Looked up here, not in the child: between fork and exec the child must not
# take the dynamic loader's lock, which another thread may have held at fork.
_PRCTL = _libc_prctl() if os.uname().sysname == "Linux" else None


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL it when the bench dies, even by a
    crash that skips every ``finally`` (Linux ``PR_SET_PDEATHSIG``)."""
    if _PRCTL is not None:  # spawn only passes this hook then
        _PRCTL(1, signal.SIGKILL)


def spawn(argv: list[str], env: dict[str, str], log_path: Path) -> subprocess.Popen:
    """Start a child with stdout and stderr to ``log_path`` (a file: a full pipe
    would stall the child)."""
    with open(log_path, "wb") as log:
        return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                env=env, start_new_session=True,
                                preexec_fn=_die_with_parent if _PRCTL is not None else None)


def stop(proc: subprocess.Popen | None, timeout: float = 10.0) -> int | None:
    """SIGTERM the child by its PID, SIGKILL it if it lingers; its exit code."""
    if proc is None:
        return None
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
    return proc.returncode


def log_tail(path: Path, lines: int = 3) -> str:
    try:
        text = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return "(no output)"
    return " | ".join(text[-lines:]) or "(no output)"


def cpu_seconds(pid: int, children: bool = True) -> float:
    """User + system CPU time of a live process, all its threads
    (``/proc/PID/stat``), and with ``children`` that of the children it has
    reaped: helpers it runs (such as ``jack_lsp``) are its work too."""
    with open(f"/proc/{pid}/stat", "rb") as f:
        stat = f.read()
    fields = stat[stat.rindex(b")") + 2:].split()   # the command name may hold spaces
    ticks = int(fields[11]) + int(fields[12])        # utime, stime: fields 14, 15 of proc(5)
    if children:
        ticks += int(fields[13]) + int(fields[14])   # cutime, cstime: 16, 17
    return ticks / _CLK_TCK


class JackDummy:
    """A private JACK server on the dummy driver, stopped by its PID."""

    def __init__(self, timeout: float = 10.0) -> None:
        self.name = f"lmbench-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        self.timeout = timeout
        self.log_path = Path(tempfile.gettempdir()) / f"{self.name}.log"
        self.proc: subprocess.Popen | None = None

    def start(self) -> JackDummy:
        missing = [tool for tool in ("jackd", "jack_wait") if shutil.which(tool) is None]
        if missing:
            raise BenchError(f"{' and '.join(missing)} not found: install JACK "
                             "(Debian: apt-get install jackd2, or tests/setup.sh)")
        env = {**os.environ, "JACK_NO_AUDIO_RESERVATION": "1"}
        self.proc = spawn(["jackd", "-n", self.name, "--no-realtime", "-d", "dummy",
                           "-r", str(SAMPLE_RATE), "-p", str(PERIOD)], env, self.log_path)
        try:
            wait = subprocess.run(["jack_wait", "-w", "-t", str(int(self.timeout))],
                                  env={**os.environ, "JACK_DEFAULT_SERVER": self.name},
                                  capture_output=True, timeout=self.timeout + 5)
            ok = wait.returncode == 0 and self.proc.poll() is None
        except subprocess.TimeoutExpired:
            ok = False
        if not ok:
            tail = log_tail(self.log_path)
            self.stop()
            raise BenchError(f"JACK server {self.name} did not start: {tail}")
        return self

    def stop(self) -> None:
        proc, self.proc = self.proc, None
        stop(proc, 5.0)

    def xruns(self) -> int:
        """XRuns jackd logged: without real-time priority a busy machine makes
        it miss cycles, and JACK drops MIDI in them."""
        try:
            return self.log_path.read_text(errors="replace").count("XRun")
        except OSError:
            return 0

    def __enter__(self) -> JackDummy:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def realtime_offset_ns() -> int:
    """CLOCK_REALTIME minus ``perf_counter``, in ns, from the tightest of a
    few back-to-back readings (kernel stamps are on the real-time clock)."""
    best: tuple[int, int] | None = None
    for _ in range(50):
        a = time.perf_counter_ns()
        r = time.clock_gettime_ns(time.CLOCK_REALTIME)
        b = time.perf_counter_ns()
        if best is None or b - a < best[0]:
            best = (b - a, r - (a + b) // 2)
    assert best is not None  # the loop ran
    return best[1]


class UdpCapture:
    """``n`` UDP sockets on 127.0.0.1 (free ports), read by one thread; every
    datagram kept as ``(perf_counter arrival, socket index, bytes)``."""

    def __init__(self, n: int) -> None:
        self.socks: list[socket.socket] = []
        self.kernel_stamps = True
        for _ in range(n):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
            try:
                sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
            except OSError:
                self.kernel_stamps = False
            sock.bind(("127.0.0.1", 0))
            sock.setblocking(False)
            self.socks.append(sock)
        self.ports = [s.getsockname()[1] for s in self.socks]
        self.datagrams: list[tuple[float, int, bytes]] = []
        self.user_minus_kernel_s: list[float] = []   # how long a datagram waited for the thread
        self._offset_ns = realtime_offset_ns()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bench-udp", daemon=True)

    def _run(self) -> None:
        selector = selectors.DefaultSelector()
        for index, sock in enumerate(self.socks):
            selector.register(sock, selectors.EVENT_READ, index)
        ancillary = socket.CMSG_SPACE(_TIMESPEC.size)
        append = self.datagrams.append
        try:
            while not self._stop.is_set():
                for key, _ in selector.select(0.05):
                    index = key.data
                    sock = self.socks[index]  # the key.fileobj, as a socket not a file-like
                    while True:
                        try:
                            data, cmsgs, _, _ = sock.recvmsg(65535, ancillary)
                        except (BlockingIOError, InterruptedError):
                            break
                        except OSError:
                            return
                        user = time.perf_counter()
                        stamp = user
                        for level, kind, raw in cmsgs:
                            if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                                sec, nsec = _TIMESPEC.unpack(raw[:_TIMESPEC.size])
                                stamp = (sec * 1_000_000_000 + nsec - self._offset_ns) / 1e9
                                self.user_minus_kernel_s.append(user - stamp)
                        append((stamp, index, data))
        finally:
            selector.close()

    def __enter__(self) -> UdpCapture:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(2.0)
        for sock in self.socks:
            sock.close()
