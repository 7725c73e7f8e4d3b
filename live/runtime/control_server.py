"""The OSC control listener: ``/live/param/<name> value`` and ``/live/preset name``.

A plain UDP socket read by one thread of its own (python-osc's threading
server starts a thread per packet and loses bursts; its dispatcher sleeps on
future bundle time tags). Packets are parsed with python-osc's packet parser;
anything malformed, unknown, oversized or of the wrong type is dropped with a
rate-limited warning. Accepted requests go to ``submit`` as
``("param", name, value)`` or ``("preset", name)``; checking them against
their bounds is the consumer's job (it owns the config).

Binds 127.0.0.1 unless told otherwise: a stage network is not a trusted one.
"""
from __future__ import annotations

import logging
import re
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pythonosc import osc_packet

log = logging.getLogger(__name__)

MAX_PACKET = 2048          # a control message is tiny; anything bigger is refused
PREFIX = "/live"
# A parameter name as live.runtime.control knows them: a dotted key or a short name,
# ASCII words joined by single dots. Nothing else can reach the consumer, so
# no name can carry a path ("..", "/"), a NUL or anything odd to a log.
PARAM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*")
_BUNDLE = b"#bundle\0"
_KNOWN_TAGS = frozenset(b",ihfdsbrmtTFN[]")  # the type tags python-osc parses


@dataclass(slots=True)
class RateLimitedLog:
    """At most one warning per ``interval_s`` per kind; the rest are counted."""

    interval_s: float = 2.0
    clock: Callable[[], float] = time.monotonic
    counts: dict = field(default_factory=dict)
    _last: dict = field(default_factory=dict)
    _suppressed: dict = field(default_factory=dict)

    def warn(self, kind: str, message: str) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        now = self.clock()
        if now - self._last.get(kind, -1e9) >= self.interval_s:
            extra = self._suppressed.pop(kind, 0)
            tail = f" (and {extra} more like it)" if extra else ""
            log.warning("%s%s", message, tail)
            self._last[kind] = now
        else:
            self._suppressed[kind] = self._suppressed.get(kind, 0) + 1


def parse_request(data: bytes, prefix: str = PREFIX) -> tuple[list[tuple], list[tuple[str, str]]]:
    """Requests and (kind, problem) rejections in one datagram. Pure."""
    if len(data) > MAX_PACKET:
        return [], [("oversized", f"control packet of {len(data)} bytes refused (max {MAX_PACKET})")]
    problem = _structure_problem(data)
    if problem:
        return [], [("malformed", f"malformed control packet ignored ({problem})")]
    try:
        packet = osc_packet.OscPacket(data)
    except Exception as err:  # noqa: BLE001 - any parse failure is the sender's
        return [], [("malformed", f"malformed control packet ignored ({type(err).__name__})")]
    requests: list[tuple] = []
    problems: list[tuple[str, str]] = []
    for timed in packet.messages:
        message = timed.message
        address = message.address
        args = list(message.params)
        if address.startswith(prefix + "/param/"):
            name = address[len(prefix) + 7:]
            if len(args) != 1 or isinstance(args[0], bool) or not isinstance(args[0], (int, float)):
                problems.append(("type", f"{address} needs one number, got {_types(args)}"))
            elif not PARAM_NAME.fullmatch(name):
                problems.append(("address", f"control address {address!r} names no parameter"))
            else:
                requests.append(("param", name, args[0]))
        elif address == prefix + "/preset":
            if len(args) != 1 or not isinstance(args[0], str):
                problems.append(("type", f"{address} needs one string, got {_types(args)}"))
            else:
                requests.append(("preset", args[0]))
        else:
            problems.append(("address", f"unknown control address {address!r} ignored"))
    return requests, problems


def _structure_problem(dgram: bytes) -> str | None:
    """What python-osc must not be shown, or None. Its parser loops forever on a
    bundle element of negative size (the index steps back onto the same size:
    fuzz case test_control_parser_survives_a_bundle_element_of_negative_size),
    and it logs on the root logger, past our rate limit, once per element it
    cannot identify and once per unknown type tag: thousands of lines from one
    packet. Checked here: element sizes, element kinds, type tags."""
    if dgram.startswith(_BUNDLE):
        index = len(_BUNDLE) + 8  # the time tag; a short one is the parser's to refuse
        while index < len(dgram):
            size = int.from_bytes(dgram[index:index + 4], "big", signed=True)
            index += 4
            if size <= 0 or index + size > len(dgram):
                return f"bundle element of {size} bytes"
            problem = _structure_problem(dgram[index:index + size])
            if problem:
                return problem
            index += size
        return None
    if not dgram.startswith(b"/"):
        return "neither a message nor a bundle"
    end = dgram.find(b"\0")
    if end < 0:
        return None  # no terminated address: the parser refuses it quietly
    tags_at = (end // 4 + 1) * 4  # the address is padded to a multiple of 4 bytes
    tags_end = dgram.find(b"\0", tags_at)
    tags = dgram[tags_at:tags_end if tags_end >= 0 else len(dgram)]
    if tags.startswith(b",") and not _KNOWN_TAGS.issuperset(tags):
        return "unsupported OSC type tag"
    return None


def _types(args: list[Any]) -> str:
    return "(" + ", ".join(type(a).__name__ for a in args) + ")" if args else "nothing"


class ControlServer:
    """Listen for control packets on ``host:port`` in a thread of its own."""

    def __init__(self, submit: Callable[[tuple], None], host: str = "127.0.0.1",
                 port: int = 9000, prefix: str = PREFIX) -> None:
        self._submit = submit
        self.host, self.port, self.prefix = host, port, prefix
        self.warnings = RateLimitedLog()
        self.accepted = 0
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def start(self) -> ControlServer:
        from live.errors import PortError
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            sock.bind((self.host, self.port))
        except OSError as err:
            sock.close()
            raise PortError(f"control listener: cannot listen on {self.host}:{self.port}: "
                            f"{err.strerror or err}") from None
        sock.settimeout(0.1)
        self.port = sock.getsockname()[1]
        self._sock = sock
        self._thread = threading.Thread(target=self._run, name="control", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        sock = self._sock
        assert sock is not None
        while not self._stop.is_set():
            try:
                data, _ = sock.recvfrom(65535)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            requests, problems = parse_request(data, self.prefix)
            for kind, text in problems:
                self.warnings.warn(kind, text)
            for request in requests:
                self.accepted += 1
                self._submit(request)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(1.0)
        if self._sock is not None:
            self._sock.close()

    def __enter__(self) -> ControlServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
