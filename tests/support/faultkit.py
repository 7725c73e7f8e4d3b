"""Tools of the fault and soak tests (docs/FAULTS.md): what the test sees of the
daemon from outside, by means of its own.

    KernelStampedRecorder   UDP receiver whose times are the kernel's arrival
                            stamps (SO_TIMESTAMPNS), so a stall of the test
                            process itself (an rtmidi call holds its GIL for
                            tens of ms) never shows as a gap in the daemon's frames
    frame_times / poses     VMC frames as arrival times and bone rotations
    rotation_gap_deg        the largest joint rotation between two poses
    osc_events              plain OSC messages of one address with their times
    rss_kb                  resident memory of a process (/proc/PID/status)
    jack_lsp / jack_peers   the JACK graph as ``jack_lsp`` (jackd2's own tool) prints it
    udp_bindings            who listens on which UDP address (/proc/net/udp)
    Inotify                 every open of a file in a directory (inotify(7))
"""
from __future__ import annotations

import atexit
import ctypes
import os
import socket
import struct
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

from tests.support.oscwire import UdpRecorder, decode, vmc_frames

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)   # Linux


def free_udp_port() -> int:
    """A port nobody listens on now (bound and released at once)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class KernelStampedRecorder(UdpRecorder):
    """A :class:`UdpRecorder` whose times are the kernel's arrival stamps,
    mapped onto ``time.perf_counter``."""

    def __init__(self, port: int = 0, host: str = "127.0.0.1") -> None:
        super().__init__(port, host)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        # the kernel stamps on CLOCK_REALTIME; perf_counter is CLOCK_MONOTONIC
        self._offset = min(((time.time() - time.perf_counter()) for _ in range(5)), key=abs)

    def _run(self) -> None:
        space = socket.CMSG_SPACE(16)
        while not self._stop.is_set():
            try:
                data, ancillary, _, _ = self.sock.recvmsg(65535, space)
            except TimeoutError:
                continue
            except OSError:
                return
            stamp = time.perf_counter()
            for level, kind, payload in ancillary:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                    sec, nsec = struct.unpack("qq", payload[:16])
                    stamp = sec + nsec * 1e-9 - self._offset
            self.datagrams.append((stamp, data))


# --- what the VMC and plain OSC streams say -------------------------------------

def frame_times(datagrams: list[tuple[float, bytes]]) -> np.ndarray:
    return np.array([t for t, _ in vmc_frames(datagrams)])


# the face layer's bones (live/output/blend.py): the gaze and the breath go on
# at rest, so a rest pose is the body without them (tests/test_face.py tests them)
LIVING = frozenset({"LeftEye", "RightEye", "Chest", "LeftShoulder", "RightShoulder"})


def poses(datagrams: list[tuple[float, bytes]]) -> list[tuple[float, dict[str, np.ndarray]]]:
    """Each VMC frame as (arrival, {bone: quaternion xyzw}), the body's bones
    without the face layer's (``LIVING``)."""
    out = []
    for t, messages in vmc_frames(datagrams):
        bones = {args[0]: np.array(args[4:8], dtype=float)
                 for address, _, args in messages
                 if address == "/VMC/Ext/Bone/Pos" and args[0] not in LIVING}
        out.append((t, bones))
    return out


def rotation_gap_deg(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> float:
    """The largest rotation (degrees) between the same bone in two poses."""
    assert a.keys() == b.keys()
    worst = 0.0
    for bone, q in a.items():
        dot = abs(float(np.dot(q, b[bone])) / (np.linalg.norm(q) * np.linalg.norm(b[bone])))
        worst = max(worst, float(np.degrees(2.0 * np.arccos(min(1.0, dot)))))
    return worst


def window(times: np.ndarray, start: float, end: float) -> tuple[float, float, int]:
    """(frames per second, longest gap in s, frames) of the frames in [start, end],
    the gaps from ``start`` to the first and from the last to ``end`` included."""
    inside = times[(times >= start) & (times <= end)]
    edges = np.concatenate([[start], inside, [end]])
    return len(inside) / (end - start), float(np.diff(edges).max()), len(inside)


def osc_events(datagrams: list[tuple[float, bytes]], address: str) -> list[tuple[float, tuple]]:
    return [(t, args) for t, data in datagrams for a, _, args in decode(data) if a == address]


# --- the process and the system -------------------------------------------------

def rss_kb(pid: int) -> int:
    """Resident set size of ``pid`` in kB, as the kernel reports it."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError(f"no VmRSS for pid {pid}")


def jack_lsp(*flags: str) -> str:
    """What ``jack_lsp`` prints for the JACK server of JACK_DEFAULT_SERVER ('' if none
    answers). Tried three times: two jack_lsp at once can collide in jackd and fail."""
    for _ in range(3):
        try:
            done = subprocess.run(["jack_lsp", *flags], capture_output=True, text=True, timeout=5)
        except subprocess.TimeoutExpired:
            continue
        if done.returncode == 0:
            return done.stdout
        time.sleep(0.05)
    return ""


def jack_ports() -> set[str]:
    return {line.strip() for line in jack_lsp().splitlines() if line.strip()}


def jack_peers(port: str) -> list[str]:
    """The ports connected to ``port`` (``jack_lsp -c`` indents them under it)."""
    peers, current = [], None
    for line in jack_lsp("-c").splitlines():
        if line and not line[0].isspace():
            current = line.strip()
        elif current == port and line.strip():
            peers.append(line.strip())
    return peers


def socket_inodes(pid: int) -> set[int]:
    out = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            out.add(int(target[8:-1]))
    return out


def udp_bindings(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every IPv4 UDP socket ``pid`` listens on (bound, not
    connected: a sink's connected socket has a peer), from /proc/net/udp."""
    inodes = socket_inodes(pid)
    out = []
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        local, remote, inode = fields[1], fields[2], int(fields[9])
        if inode in inodes and remote == "00000000:0000":
            hex_ip, hex_port = local.split(":")
            ip = socket.inet_ntoa(struct.pack("<I", int(hex_ip, 16)))
            out.append((ip, int(hex_port, 16)))
    return out


def wait_for(predicate, timeout: float, step: float = 0.1):
    """Poll ``predicate`` until it returns something true; that value, or None at ``timeout``."""
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() >= end:
            return value or None
        time.sleep(step)


class Inotify:
    """Every IN_OPEN / IN_ACCESS of a file in ``directory`` (inotify(7) via libc)."""

    IN_ACCESS, IN_OPEN = 0x1, 0x20

    def __init__(self, directory: Path) -> None:
        self._libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self._libc.inotify_init1(os.O_NONBLOCK)
        if self.fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1")
        wd = self._libc.inotify_add_watch(self.fd, str(directory).encode(), self.IN_OPEN | self.IN_ACCESS)
        if wd < 0:
            raise OSError(ctypes.get_errno(), "inotify_add_watch")

    def events(self) -> list[tuple[int, str]]:
        """(mask, file name) of what happened since the last call."""
        out = []
        while True:
            try:
                data = os.read(self.fd, 65536)
            except BlockingIOError:
                return out
            i = 0
            while i < len(data):
                _, mask, _, length = struct.unpack_from("iIII", data, i)
                name = data[i + 16:i + 16 + length].rstrip(b"\0").decode(errors="replace")
                out.append((mask, name))
                i += 16 + length

    def close(self) -> None:
        os.close(self.fd)


_SINK_CHILD = """
import sys, mido
from live.midi import ports
port = ports.open_input(virtual_name=sys.argv[1], api="jack")
print("ready " + port.name, flush=True)
while True:
    item = port.queue.get(timeout=0.1)
    if item is not None:
        print(" ".join(map(str, item.message.bytes())), flush=True)
"""


class MidiSinkProcess:
    """A virtual MIDI input in a child process (a stand-in synth), for tests
    that kill the JACK server under it: a client of a dead server must never
    live in the test process itself, where libjack would carry it into every
    later test (a close that hangs, a crash at exit)."""

    def __init__(self, name: str) -> None:
        import sys
        self.proc = subprocess.Popen([sys.executable, "-c", _SINK_CHILD, name],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True, cwd=Path(__file__).parent.parent.parent)
        first = self.proc.stdout.readline().split()
        if first[:1] != ["ready"]:
            self.stop()
            raise RuntimeError(f"the MIDI sink {name!r} did not open")
        self.name = first[1]
        self._lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        atexit.register(self.stop)     # never outlives the test run, whatever fails

    def _read(self) -> None:
        for line in self.proc.stdout:
            self._lines.append(line)

    def drain(self):
        """Every message received since the last call, as mido messages."""
        import mido
        lines, self._lines = self._lines, []
        return [mido.Message.from_bytes([int(b) for b in line.split()]) for line in lines]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
