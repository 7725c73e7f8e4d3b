"""How close live.midi.polled_input's input stamps are to arrival, and what its
polling adds to the latency (a benchmark, run by hand; not a test).

    python -m tests.support.input_bench [--rate 200] [--seconds 20] [--load]

On a private real-time JACK dummy server, ``tests.support.midi_flood`` sends
``rate`` messages a second into two readers at once: our input (in this
process, a worker thread taking its queue as the daemon's does) and a
reference in a process of its own that stamps each message with
``time.perf_counter`` in a python-rtmidi callback, in JACK's process thread,
as live-motion's input did before (nothing else runs Python there, so the
callback is called within microseconds of arrival). Both clocks are
CLOCK_MONOTONIC, so stamps compare across processes. Printed, one JSON line:
our stamp less the reference's (how close), and from our stamp to the
worker taking the message (the latency the input adds) -- median, p95, p99.
``--load``: a CPU burner on the last core and a thread of this process
busy in Python, as in tests/test_input_flood.py.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).parent.parent


def reference(port: str) -> int:
    """The reference reader: a virtual input ``port``; prints its full name,
    stamps in the callback until a line on stdin, then prints the stamps."""
    import rtmidi

    stamps: list[tuple[float, list[int]]] = []

    def stamp(event, _data) -> None:
        stamps.append((time.perf_counter(), event[0]))

    rt = rtmidi.MidiIn(rtmidi.API_UNIX_JACK, name="bench-ref", queue_size_limit=65536)
    rt.open_virtual_port(port)
    rt.ignore_types(sysex=False, timing=False, active_sense=False)
    rt.set_callback(stamp)
    print(json.dumps({"port": f"bench-ref:{port}"}), flush=True)
    sys.stdin.readline()
    rt.cancel_callback()
    print(json.dumps(stamps), flush=True)
    rt.close_port()
    return 0


def quantiles(values: list[float]) -> dict[str, float]:
    v = sorted(values)
    pick = lambda q: round(v[min(len(v) - 1, int(q * len(v)))] * 1e3, 3)  # noqa: E731
    return {"median_ms": pick(0.5), "p95_ms": pick(0.95), "p99_ms": pick(0.99),
            "min_ms": round(v[0] * 1e3, 3), "max_ms": round(v[-1] * 1e3, 3)}


def bench(rate: float, seconds: float, load: bool) -> dict:
    from live.midi.polled_input import open_input
    from tests.support.jack import JackServer
    from tests.support.machine_load import Worker, cpu_burner, gil_hog, realtime_child, settled

    with JackServer(realtime=True) as server:
        os.environ["JACK_DEFAULT_SERVER"] = server.name
        ref = subprocess.Popen([sys.executable, "-m", "tests.support.input_bench", "--reference", "in"],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT)
        ref_port = json.loads(ref.stdout.readline())["port"]
        loaded = (cpu_burner(), gil_hog()) if load else ()
        with open_input(virtual_name="bench-in", api="jack") as inp, Worker(inp.queue) as worker, \
                contextlib.ExitStack() as stack:
            for context in loaded:
                stack.enter_context(context)
            sender = subprocess.Popen([sys.executable, "-m", "tests.support.midi_flood", "bench-out",
                                       "--virtual", "--seconds", str(seconds), "--rate", str(rate)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                      cwd=ROOT, preexec_fn=realtime_child)
            source = json.loads(sender.stdout.readline())["port"]
            for target in (inp.name, ref_port):
                subprocess.run(["jack_connect", source, target], check=True, timeout=10)
            sender.stdin.write("go\n")
            sender.stdin.flush()
            sent = json.loads(sender.stdout.readline())
            sender.wait(10)
            settled(lambda: len(worker.items))
        ref.stdin.write("stop\n")
        ref.stdin.flush()
        theirs = json.loads(ref.stdout.readline())
        ref.wait(10)
    ours = worker.items
    pairs = matched(ours, theirs)
    return {"rate": rate, "seconds": seconds, "load": load, "sent": sent["sent"],
            "ours": len(ours), "reference": len(theirs), "compared": len(pairs),
            "our_stamp_less_reference": quantiles([a - b for a, b in pairs]),
            "stamp_to_worker": quantiles(worker.delays)}


def matched(ours: list, theirs: list) -> list[tuple[float, float]]:
    """Our stamp and the reference's for the same messages: all of them, in
    order, when both readers got the same; else only those whose bytes occur
    once in each (a reader that lost some cannot be lined up by position)."""
    if [tuple(b) for _, b in ours] == [tuple(b) for _, b in theirs]:
        return [(a, b) for (a, _), (b, _) in zip(ours, theirs, strict=True)]

    def once(items: list) -> dict:
        count = Counter(tuple(b) for _, b in items)
        return {tuple(b): t for t, b in items if count[tuple(b)] == 1}

    mine, other = once(ours), once(theirs)
    return [(mine[key], other[key]) for key in mine.keys() & other.keys()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=200.0)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--load", action="store_true")
    parser.add_argument("--reference", metavar="PORT", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.reference:
        return reference(args.reference)
    print(json.dumps(bench(args.rate, args.seconds, args.load)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
