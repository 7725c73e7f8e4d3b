"""Play a MIDI file into a MIDI port in real time, as a sequencer does.

FILE is a Standard MIDI File, or ``demo`` (Bach's Air on the G String, shipped
with the package). --to names an output port by any unique part of its name
(see ``live-motion ports``); when no port matches, a virtual output
``live-motion:NAME`` is created for others to connect to (--virtual forces
that), and playing starts after --lead seconds so there is time to connect.
Without --to, a virtual output ``live-motion:replay`` is created.

Messages are paced by absolute deadlines on a monotonic clock. Unless
--no-clock, MIDI Start, 24-per-beat Timing Clock from the file's tempo map and
Stop are sent, so a listener can follow the tempo. Ctrl-C sends note-offs,
All Notes Off and Stop, and closes the port.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Name
from live.midi import file_player as player
from live.midi.apis import API_CHOICES
from live.midi.output_port import open_output

DEMO = Path(__file__).resolve().parent.parent / "data" / "bach_air_bwv1068.mid"


def resolve_file(name: str) -> Path:
    return DEMO if name == "demo" else Path(name)


LEAD = Bounded(0.0, 600.0)      # seconds before the first message: time to connect by hand


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=MidiFile(), metavar="FILE", help="a .mid file, or 'demo'")
    parser.add_argument("--to", type=Name("thru.port"), metavar="PORT", default=None,
                        help="output port (unique part of its name); unmatched: a new virtual output")
    parser.add_argument("--virtual", action="store_true",
                        help="always create a virtual output named by --to")
    parser.add_argument("--api", choices=API_CHOICES, default="auto",
                        help="MIDI API (default auto: JACK if a server is running, else ALSA)")
    parser.add_argument("--speed", type=Bounded(player.MIN_SPEED, player.MAX_SPEED), default=1.0, metavar="X",
                        help="tempo factor (default 1.0; 2 plays twice as fast)")
    parser.add_argument("--no-clock", action="store_true",
                        help="send no MIDI Start/Clock/Stop")
    parser.add_argument("--lead", type=LEAD, default=None, metavar="S",
                        help="seconds before the first message (default 0, or 2 for a virtual output)")


def run(args: argparse.Namespace) -> int:
    from live.midi.smf import read_midi  # the reader is only needed here

    path = resolve_file(args.file)
    data = read_midi(path)
    for warning in data.warnings:
        print(f"live-motion: {path}: warning: {warning}", file=sys.stderr)
    events = player.schedule(data, speed=args.speed, clock=not args.no_clock)
    checks.start_work()
    target = args.to if args.to is not None else "replay"
    virtual = True if (args.virtual or args.to is None) else None
    with open_output(target, args.api, virtual=virtual) as port:
        lead = args.lead if args.lead is not None else (2.0 if port.virtual else 0.0)
        kind = "virtual output" if port.virtual else "output"
        length = events[-1][0] if events else 0.0
        print(f"playing {path.name} ({length:.1f} s, {len(events)} messages) "
              f"into {kind} {port.name!r} ({port.api.upper()})", flush=True)
        report = player.play(events, port.send, lead_s=lead)
        failures = port.send_failures
    if failures:
        print(f"live-motion: warning: {failures} messages could not be sent to {target!r}", file=sys.stderr)
    if report.interrupted:
        print(f"stopped after {report.sent} of {report.total} messages", file=sys.stderr)
        return 130
    print(f"done: {report.sent} messages, lateness median {report.late_median_s * 1e3:.2f} ms, "
          f"max {report.late_max_s * 1e3:.2f} ms")
    return 0
