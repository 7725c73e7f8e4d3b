"""The floor of ``bench live``: a bare loop that sends what the daemon sends and
does nothing else, run as its own process so its CPU time is its own.

    python -m live.bench.floor --fps 60 --to 127.0.0.1:PORT [--to ...] --stats-json F

It schedules frames exactly as the daemon's frame thread does (a
``FrameClock`` of absolute deadlines, the same sleep slices) and sends, per
avatar, the VMC datagrams of one fixed pose (the rig's rest pose) that were
encoded once before the loop, with ``/VMC/Ext/OK`` and ``/VMC/Ext/T`` in a
frame every ``--status-interval`` seconds as the encoder does, over a
connected non-blocking UDP socket as ``live.output.sinks`` uses. No pose, no
encoding, no threads: what is left is the cost of waking at the deadlines and
of the system calls. It runs until SIGTERM, then writes the clock's figures
in the daemon's ``--stats-json`` terms.
"""
from __future__ import annotations

import argparse
import json
import signal
import socket
from pathlib import Path

from live.body.rig import DEFAULT_RIG, rest_pose
from live.body.rigs import load_rig
from live.config.sections import LiveSection
from live.output.vmc import VmcEncoder
from live.runtime.band import parse_endpoint
from live.runtime.frame_clock import FrameClock, realtime_priority


def frames_for(rig_name: str, status_interval_s: float) -> tuple[list[bytes], list[bytes]]:
    """The datagrams of one fixed pose: (with OK and T, without)."""
    rig = load_rig(rig_name)
    pose = rest_pose(rig)
    encoder = VmcEncoder(rig, bundled=True, status_interval_s=status_interval_s)
    with_status = encoder.encode(pose, 0.0)
    plain = encoder.encode(pose, 0.0)       # OK/T are not due again at the same t
    return with_status, plain


def run_loop(fps: float, targets: list[tuple[str, int]], rig_name: str,
             status_interval_s: float, priority: int = 0) -> dict:
    with_status, plain = frames_for(rig_name, status_interval_s)
    priority = realtime_priority(priority)      # as the daemon's frame thread asks for
    socks = []
    for host, port in targets:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setblocking(False)
        sock.connect((host, port))
        socks.append(sock)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(True))
    clock = FrameClock(fps)
    status_every = max(1, round(status_interval_s * fps))
    sent = failed = 0
    clock.start()
    k = 0
    while True:
        deadline = clock.wait(stop=lambda: bool(stopping))
        if deadline is None:
            break
        datagrams = with_status if k % status_every == 0 else plain
        k += 1
        for sock in socks:
            for datagram in datagrams:
                try:
                    sock.send(datagram)
                    sent += 1
                except OSError:     # no receiver yet, a full buffer: as the sink, count and go on
                    failed += 1
                    break
    for sock in socks:
        sock.close()
    stats = clock.stats
    return {"fps_target": fps, "avatars": len(targets), "frames": stats.frames,
            "late_frames": stats.late, "skipped_frames": stats.skipped,
            "scheduling_error_ms": stats.recent(),
            "worst_scheduling_error_ms": round(stats.worst_error_s * 1e3, 3),
            "frame_thread_priority": priority,
            "datagrams_sent": sent, "send_failures": failed,
            "datagrams_per_frame": len(plain), "bytes_per_frame": sum(map(len, plain))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m live.bench.floor", description=__doc__)
    parser.add_argument("--fps", type=float, required=True)
    parser.add_argument("--to", action="append", required=True, metavar="HOST:PORT",
                        help="one VMC receiver per avatar")
    parser.add_argument("--rig", default=DEFAULT_RIG)
    parser.add_argument("--status-interval", type=float, default=1.0)
    parser.add_argument("--priority", type=int, default=LiveSection().frame_priority,
                        help="realtime priority, as live.frame_priority (0: ordinary)")
    parser.add_argument("--stats-json", required=True, metavar="FILE")
    args = parser.parse_args(argv)
    doc = run_loop(args.fps, [parse_endpoint(t) for t in args.to], args.rig, args.status_interval,
                   args.priority)
    Path(args.stats_json).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
