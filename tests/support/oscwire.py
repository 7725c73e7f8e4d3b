"""An independent OSC 1.0 decoder for the tests (not python-osc's, so what the
package encodes is checked by a second implementation), and a UDP recorder."""
from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np

from live.body.rig import Pose


def _string(data: bytes, i: int) -> tuple[str, int]:
    end = data.index(b"\x00", i)
    return data[i:end].decode(), (end + 4) & ~3


def decode(data: bytes) -> list[tuple[str, str, tuple]]:
    """Every message in a datagram as (address, type tags, args); bundles flattened."""
    if data.startswith(b"#bundle\x00"):
        assert len(data) >= 16
        out, i = [], 16
        while i < len(data):
            (size,) = struct.unpack(">i", data[i:i + 4])
            assert size % 4 == 0 and i + 4 + size <= len(data)
            out += decode(data[i + 4:i + 4 + size])
            i += 4 + size
        return out
    address, i = _string(data, 0)
    tags, i = _string(data, i)
    assert tags.startswith(",")
    args = []
    for tag in tags[1:]:
        if tag == "f":
            args.append(struct.unpack(">f", data[i:i + 4])[0])
            i += 4
        elif tag == "i":
            args.append(struct.unpack(">i", data[i:i + 4])[0])
            i += 4
        elif tag == "d":
            args.append(struct.unpack(">d", data[i:i + 8])[0])
            i += 8
        elif tag == "s":
            value, i = _string(data, i)
            args.append(value)
        else:
            raise AssertionError(f"unexpected type tag {tag!r}")
    assert i == len(data), "trailing bytes"
    return [(address, tags[1:], tuple(args))]


class UdpRecorder:
    """Receive every datagram on ``host:port`` (default a free loopback port),
    stamped on arrival."""

    def __init__(self, port: int = 0, host: str = "127.0.0.1") -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        self.sock.bind((host, port))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.datagrams: list[tuple[float, bytes]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            except OSError:
                return
            self.datagrams.append((time.perf_counter(), data))

    def __enter__(self) -> UdpRecorder:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(1.0)
        self.sock.close()


def vmc_frames(datagrams: list[tuple[float, bytes]]) -> list[tuple[float, list]]:
    """Group VMC datagrams into frames: each ends with /VMC/Ext/Blend/Apply;
    a frame's time is the arrival of its last datagram."""
    frames, current = [], []
    for t, data in datagrams:
        messages = decode(data)
        current += messages
        if any(m[0] == "/VMC/Ext/Blend/Apply" for m in messages):
            frames.append((t, current))
            current = []
    return frames


def hanim_pose(rig, messages):
    """A Pose back from one VMC frame (Unity axes -> H-Anim)."""
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (len(rig), 1))
    root = rig.offsets[0].copy()
    by_bone = {b: j for j, b in enumerate(rig.unity_bones) if b}
    for address, _tags, args in messages:
        if address == "/VMC/Ext/Bone/Pos":
            if args[0] not in by_bone:    # the eyes: the face's gaze (live/output/blend.py), no rig joint
                continue
            x, y, z, w = args[4:8]
            rot[by_bone[args[0]]] = (x, -y, -z, w)
        elif address == "/VMC/Ext/Root/Pos":
            root = root + np.array([-args[1], args[2], args[3]])
    return Pose(root, rot)
