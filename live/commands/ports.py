"""List MIDI input and output ports (JACK or ALSA).

Inputs are the ports ``live-motion run --from NAME`` can listen to; outputs are
the ports ``live-motion replay FILE --to NAME`` and MIDI thru can send to.
Any unique part of a name will do, in any case.
"""
from __future__ import annotations

import argparse

from live.commands import checks
from live.midi.apis import API_CHOICES, list_ports, resolve_api


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--api", choices=API_CHOICES, default="auto",
                        help="MIDI API (default auto: JACK if a server is running, else ALSA)")


def run(args: argparse.Namespace) -> int:
    checks.start_work()
    api = resolve_api(args.api)
    inputs, outputs = list_ports(api)
    print(f"MIDI API: {api.upper()}")
    for title, names in (("inputs", inputs), ("outputs", outputs)):
        print(f"{title} ({len(names)}):")
        for name in names:
            print(f"  {name}")
        if not names:
            print("  (none)")
    return 0
