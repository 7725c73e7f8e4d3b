"""A MIDI flood for the fault tests (docs/FAULTS.md): a test-owned sender that writes
``rate`` messages a second into a port, in a process of its own.

    python -m tests.support.midi_flood PORT --seconds 30 --rate 5000   -> one JSON line on stdout
    python -m tests.support.midi_flood --virtual NAME ...               a virtual output instead: prints
                                                                {"port": ...}, floods on a line on stdin

It runs as a separate process so that its pacing loop neither competes with
the test's UDP recorder for the GIL nor is slowed by it, as an external
device would be. Pacing: JACK drops messages sent back to back
(~300 of 1000 arrive), so each message waits for its absolute deadline ``k / rate``
and for a minimum spacing; the thread's timer slack is cut to 1 us
(``PR_SET_TIMERSLACK``) because Linux's default 50 us slack alone makes
``sleep`` overshoot a 0.2 ms period by a quarter.

The mix (:func:`flood_messages`, a pure function so the test can count what it
sent) cycles through ten messages: a note_on/note_off pair and a note_on with
no note_off on the melody channel (chord merges and notes the next onset
ends), a pair on the rhythm channel, a pair on another channel, two control
changes, a Timing Clock and a pitch bend.
"""
from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import random
import sys
import time
from collections import Counter
from collections.abc import Iterator

import mido

MELODY, RHYTHM, OTHER = 0, 1, 4     # mido channels (1, 2 and 5 as musicians count)
PR_SET_TIMERSLACK = 29


def flood_messages(n: int, seed: int = 1) -> Iterator[mido.Message]:
    """``n`` messages of the flood mix, the same for the same seed."""
    rng = random.Random(seed)
    k = 0
    while True:
        pitch = rng.randrange(40, 90)
        cycle = (
            mido.Message("note_on", channel=MELODY, note=pitch, velocity=rng.randrange(1, 128)),
            mido.Message("note_off", channel=MELODY, note=pitch),
            mido.Message("note_on", channel=RHYTHM, note=36, velocity=100),
            mido.Message("note_off", channel=RHYTHM, note=36),
            mido.Message("control_change", channel=MELODY, control=1, value=k % 128),
            mido.Message("clock"),
            mido.Message("note_on", channel=OTHER, note=pitch, velocity=64),
            mido.Message("note_off", channel=OTHER, note=pitch),
            mido.Message("pitchwheel", channel=MELODY, pitch=(k * 97) % 16000 - 8000),
            mido.Message("note_on", channel=MELODY, note=min(127, pitch + 1), velocity=50),
        )
        for message in cycle:
            if n <= 0:
                return
            yield message
            n -= 1
        k += 1


def kinds(messages: Iterator[mido.Message]) -> Counter:
    """Counts by (type, channel) of what a flood sends."""
    return Counter((m.type, getattr(m, "channel", None)) for m in messages)


def flood(port_name: str, seconds: float, rate: float, seed: int = 1,
          min_gap_s: float = 0.0001, virtual: bool = False) -> dict:
    """Send ``seconds * rate`` messages of the mix into ``port_name`` (JACK).

    ``virtual``: open a virtual output of that name instead, say its full name
    on stdout and wait for a line on stdin (the test connects it meanwhile, to
    the daemon and to an independent receiver). ``min_gap_s``: the spacing
    when catching up after the process was descheduled."""
    from live.midi.output_port import open_output

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).prctl(PR_SET_TIMERSLACK, 1000)     # 1 us, this thread only
    n = int(seconds * rate)
    period = 1.0 / rate
    spacing_min = float("inf")
    with open_output(port_name, api="jack", virtual=virtual) as out:
        if virtual:
            print(json.dumps({"port": out.name}), flush=True)
            sys.stdin.readline()
        t0 = time.perf_counter()
        last = t0 - 1.0
        for k, message in enumerate(flood_messages(n, seed)):
            due = max(t0 + k * period, last + min_gap_s)
            while (remaining := due - time.perf_counter()) > 0:
                time.sleep(remaining)
            now = time.perf_counter()
            out.send(message)
            spacing_min = min(spacing_min, now - last)
            last = now
        elapsed = time.perf_counter() - t0
        failures = out.send_failures
    return {"sent": n, "elapsed_s": elapsed, "rate": n / elapsed, "send_failures": failures,
            "min_spacing_s": spacing_min, "t0": t0}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("port")
    parser.add_argument("--virtual", action="store_true", help="PORT names a virtual output to open")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--rate", type=float, default=5000.0)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    print(json.dumps(flood(args.port, args.seconds, args.rate, args.seed, virtual=args.virtual)),
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
