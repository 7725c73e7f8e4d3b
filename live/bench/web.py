"""The web sink's cost per client (``bench live``'s web table).

In this process: a :class:`live.web.server.WebServer` of one performer, a
thread that offers it an encoded frame of the adult rig at ``fps`` (as the
daemon's frame thread does through ``WebSink.submit``), and N pages as N
WebSocket readers in a child process (so their CPU is not counted here).
Figures: the process's CPU over the window with N readers and with none,
the difference per reader as a share of a core and in microseconds a frame,
and the frame thread's own cost of a submit (encoding and offering).

    web_cost(fps, clients, seconds) -> dict
"""
from __future__ import annotations

import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np

from live.web import require

READER = """
import sys, threading, time
from websockets.sync.client import connect
port, n, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
got = [0] * n
def read(k):
    with connect(f"ws://127.0.0.1:{port}/ws", max_size=None) as ws:
        end = time.monotonic() + seconds
        try:
            while time.monotonic() < end:
                ws.recv(1)
                got[k] += 1
        except Exception:      # the frames stopped: the window is over
            pass
threads = [threading.Thread(target=read, args=(k,)) for k in range(n)]
for t in threads: t.start()
for t in threads: t.join()
print(sum(got))
"""


def _window(server: Any, encoder: Any, pose: Any, fps: float, readers: int,
            seconds: float) -> dict[str, float]:
    child = None
    if readers:
        child = subprocess.Popen([sys.executable, "-c", READER, str(server.port), str(readers),
                                  str(seconds + 2.0)], stdout=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 20.0
        while server.n_clients < readers and time.monotonic() < deadline:
            time.sleep(0.05)
    submit_s: list[float] = []
    stop = threading.Event()

    def produce() -> None:
        period, k = 1.0 / fps, 0
        start = time.perf_counter()
        while not stop.is_set():
            t0 = time.thread_time()
            if server.n_clients:
                server.offer(0, encoder.encode(pose, k * period))
            else:
                server.count_submitted()
            submit_s.append(time.thread_time() - t0)
            k += 1
            time.sleep(max(0.0, start + k * period - time.perf_counter()))

    producer = threading.Thread(target=produce, daemon=True)
    producer.start()
    time.sleep(0.5)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    time.sleep(seconds)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    stop.set()
    producer.join()
    if child is not None:
        child.communicate(timeout=30)
        deadline = time.monotonic() + 10.0
        while server.n_clients and time.monotonic() < deadline:   # gone before the next window
            time.sleep(0.05)
    return {"cpu_share": cpu / wall, "submit_us": float(np.median(submit_s) * 1e6)}


def web_cost(fps: float, clients: list[int], seconds: float) -> dict[str, Any]:
    require()
    from live.body.rig import rest_pose
    from live.body.rigs import load_rig
    from live.web.files import avatar_of, avatar_url
    from live.web.protocol import FrameEncoder, shown
    from live.web.server import WebServer
    rig = load_rig("adult")
    encoder = FrameEncoder(rig, 0)
    pose = rest_pose(rig)
    show = shown(["bench"], [avatar_url(0)], [encoder], fps)
    rows = []
    with WebServer("127.0.0.1", 0, show, [avatar_of("adult")], max_clients=max(clients + [1])) as server:
        base = _window(server, encoder, pose, fps, 0, seconds)
        for n in (c for c in clients if c > 0):
            w = _window(server, encoder, pose, fps, n, seconds)
            per = (w["cpu_share"] - base["cpu_share"]) / n
            rows.append({"fps": fps, "clients": n, "cpu_share": w["cpu_share"],
                         "per_client_share": per, "per_client_us_per_frame": per / fps * 1e6,
                         "submit_us": w["submit_us"]})
        dropped = server.stats().dropped
    return {"fps": fps, "seconds": seconds, "bytes_per_frame": len(encoder.encode(pose, 0.0)),
            "cpu_share_no_client": base["cpu_share"], "cases": rows, "dropped": dropped}
