"""The page's server: HTTP for the page and its files, a WebSocket for frames.

The library is ``websockets`` (the ``[web]`` extra), not aiohttp: it is
small (one pure-Python package, no dependencies), well kept, asyncio, and
its ``process_request`` hook answers plain HTTP GETs on the same port, which
is all the page needs (a dozen static files and the avatar). aiohttp would
bring a web framework and five dependencies for the same two jobs.

One thread runs an asyncio loop with the server. The frame thread never
waits for it: :meth:`WebServer.offer` puts a performer's latest frame in a
slot (replacing the one there) and, once per batch of offers, wakes the
loop (``call_soon_threadsafe``, one write to a pipe). Each client has its own
coroutine that sends, per performer, the newest frame it has not sent yet;
while a send waits on a slow or stalled client (the socket's buffers full),
newer frames replace older ones in the slot, and that client skips them
(counted as dropped). The other clients and every other sink go on as before.

    server = WebServer("127.0.0.1", 8765, show, avatars, max_clients=8).start()
    server.offer(0, frame_bytes)     # any thread; never blocks
    server.stats() -> WebStats
    server.close()

``WebSink`` is the ``live.output.sink.Sink`` of one performer: the frame
thread's ``submit`` encodes the frame (only while a page is connected) and
offers it.
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
import threading
from collections.abc import Sequence
from pathlib import Path

from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from live.errors import PortError
from live.output.sink import Cue, Frame, WebStats
from live.web.files import ServedFile, lookup, served_files
from live.web.protocol import FrameEncoder, Show

log = logging.getLogger(__name__)

WS_PATH = "/ws"
START_TIMEOUT_S = 10.0
CLOSE_TIMEOUT_S = 2.0
FULL_CODE = 1013        # "try again later": the page retries
# What may wait for one client, in the kernel and in asyncio's buffer: a page
# that falls this far behind (about 20 frames of one avatar) skips frames
# instead of showing old ones ever later.
SEND_BUFFER = 2 ** 14
WRITE_LIMIT = 2 ** 14


class _Client:
    __slots__ = ("event", "sent", "dropped", "last")

    def __init__(self, last: list[int]) -> None:
        self.event = asyncio.Event()
        self.sent = 0
        self.dropped = 0
        self.last = last           # per performer, the sequence number last sent

    def behind(self, seq: list[int]) -> int:
        """Frames newer than the last sent that will be skipped (all but the newest)."""
        return sum(max(0, s - last - 1) for s, last in zip(seq, self.last, strict=True))


class WebServer:
    def __init__(self, host: str, port: int, show: Show, avatars: Sequence[Path],
                 max_clients: int = 8) -> None:
        self.host, self.port = host, int(port)
        self.show = show
        self.max_clients = max_clients
        self.files = served_files(avatars)
        self._hello = show.hello()
        n = len(show.performers)
        self._lock = threading.Lock()
        self._latest: list[bytes | None] = [None] * n
        self._seq = [0] * n
        self._wake_pending = False
        self._clients: set[_Client] = set()
        self.n_clients = 0                   # read by the sinks without the lock (an int)
        self._n = dict.fromkeys(("submitted", "connections", "refused", "sent", "dropped",
                                 "requests", "not_found"), 0)
        self._cache: dict[Path, bytes] = {}
        self._loop: asyncio.AbstractEventLoop | None = None
        self._server: Server | None = None
        self._thread: threading.Thread | None = None
        self._started = threading.Event()
        self._closing: asyncio.Event | None = None
        self._error: BaseException | None = None

    # --- lifecycle -------------------------------------------------------------

    def start(self) -> WebServer:
        if self._thread is not None:
            return self
        self._thread = threading.Thread(target=self._run, name="web", daemon=True)
        self._thread.start()
        if not self._started.wait(START_TIMEOUT_S):
            raise PortError(f"web: the server did not start within {START_TIMEOUT_S:g} s")
        if self._error is not None:
            self._thread.join(1.0)
            self._thread = None
            err = self._error
            why = getattr(err, "strerror", None) or err
            raise PortError(f"web: cannot listen on {self.host}:{self.port}: {why}") from None
        return self

    def close(self) -> None:
        """Close every connection (the pages keep the last pose and retry),
        stop the loop, join its thread."""
        loop, thread, closing = self._loop, self._thread, self._closing
        if thread is None or loop is None or closing is None:
            return
        with contextlib.suppress(RuntimeError):     # the loop already ended
            loop.call_soon_threadsafe(closing.set)
        thread.join(2 * CLOSE_TIMEOUT_S)
        if thread.is_alive():
            log.warning("web: the server's thread did not stop within %g s", 2 * CLOSE_TIMEOUT_S)
        self._thread = None

    def __enter__(self) -> WebServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    # --- the frame thread's side ---------------------------------------------------

    def offer(self, index: int, data: bytes) -> None:
        """A performer's newest frame; never blocks on a client."""
        with self._lock:
            self._n["submitted"] += 1
            self._latest[index] = data
            self._seq[index] += 1
            if self._wake_pending or not self._clients:
                return
            self._wake_pending = True
        loop = self._loop
        if loop is not None:
            with contextlib.suppress(RuntimeError):   # closing
                loop.call_soon_threadsafe(self._wake)

    def count_submitted(self) -> None:
        with self._lock:
            self._n["submitted"] += 1

    def stats(self, name: str = "web") -> WebStats:
        with self._lock:
            n = dict(self._n)
            clients = list(self._clients)
            behind = sum(c.behind(self._seq) for c in clients)   # a stalled client's, so far
        sent = n.pop("sent") + sum(c.sent for c in clients)
        dropped = n.pop("dropped") + sum(c.dropped for c in clients) + behind
        return WebStats(name=name, clients=len(clients), sent=sent, dropped=dropped, **n)

    # --- the loop ----------------------------------------------------------------

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)             # this thread's: gather() below looks it up
        self._loop = loop
        try:
            loop.run_until_complete(self._main())
        finally:
            tasks = asyncio.all_tasks(loop)      # connections that outlived the close
            for task in tasks:
                task.cancel()
            if tasks:
                loop.run_until_complete(asyncio.gather(*tasks, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.close()

    async def _main(self) -> None:
        self._closing = asyncio.Event()
        try:
            self._server = await serve(
                self._connection, self.host, self.port, process_request=self._http,
                compression=None,          # frames are floats: deflate would cost CPU for little
                max_size=2 ** 16, max_queue=4, write_limit=WRITE_LIMIT,
                close_timeout=CLOSE_TIMEOUT_S / 2, server_header=None)
        except (OSError, ValueError) as err:
            self._error = err
            self._started.set()
            return
        sockets = self._server.sockets
        if sockets:
            self.port = sockets[0].getsockname()[1]
        self._started.set()
        await self._closing.wait()
        await asyncio.sleep(0.05)      # the rest pose submitted at exit goes out first
        self._server.close()
        with contextlib.suppress(TimeoutError):
            async with asyncio.timeout(CLOSE_TIMEOUT_S):
                await self._server.wait_closed()

    def _wake(self) -> None:
        with self._lock:
            self._wake_pending = False
            clients = list(self._clients)
        for client in clients:
            client.event.set()

    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        path = request.path.split("?", 1)[0]
        if path == WS_PATH:
            return None                                  # the WebSocket handshake
        with self._lock:
            self._n["requests"] += 1
        served = lookup(self.files, request.path)
        if served is None:
            with self._lock:
                self._n["not_found"] += 1
            return connection.respond(404, "not found\n")
        try:
            body = self._body(served)
        except OSError as err:
            log.warning("web: cannot read %s: %s", served.path, err.strerror or err)
            return connection.respond(500, "cannot read the file\n")
        headers = Headers([("Content-Type", served.content_type),
                           ("Content-Length", str(len(body))),
                           ("Cache-Control", "max-age=3600" if served.cache else "no-store"),
                           ("X-Content-Type-Options", "nosniff"),
                           ("Connection", "close")])
        return Response(200, "OK", headers, body)

    def _body(self, served: ServedFile) -> bytes:
        if not served.cache:
            return served.path.read_bytes()
        body = self._cache.get(served.path)
        if body is None:
            body = self._cache[served.path] = served.path.read_bytes()
        return body

    async def _connection(self, ws: ServerConnection) -> None:
        with self._lock:
            client = _Client(list(self._seq))        # a page starts at the frame after these
            full = len(self._clients) >= self.max_clients
            if full:
                self._n["refused"] += 1
            else:
                self._n["connections"] += 1
                self._clients.add(client)
                self.n_clients = len(self._clients)
        if full:
            await ws.close(FULL_CODE, f"at most {self.max_clients} pages")
            return
        sock = ws.transport.get_extra_info("socket")
        if sock is not None:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SEND_BUFFER)
        reader = asyncio.get_running_loop().create_task(self._drain(ws))
        try:
            await ws.send(self._hello)
            await self._feed(ws, client)
        except ConnectionClosed:
            pass
        finally:
            reader.cancel()
            with self._lock:
                self._clients.discard(client)
                self.n_clients = len(self._clients)
                self._n["sent"] += client.sent
                self._n["dropped"] += client.dropped

    async def _feed(self, ws: ServerConnection, client: _Client) -> None:
        last = client.last
        n = len(last)
        while True:
            await client.event.wait()
            client.event.clear()
            with self._lock:
                due = [(i, self._latest[i], self._seq[i]) for i in range(n)
                       if self._seq[i] != last[i]]
            for i, data, seq in due:
                if data is None:
                    continue
                with self._lock:
                    client.dropped += max(0, seq - last[i] - 1)
                    last[i] = seq
                await ws.send(data)       # waits while this client's buffers are full
                client.sent += 1

    @staticmethod
    async def _drain(ws: ServerConnection) -> None:
        """Read (and ignore) what the page sends, so its pings and close arrive."""
        with contextlib.suppress(ConnectionClosed):
            async for _ in ws:
                pass


class WebSink:
    """One performer's frames to the web server (``live.output.sink.Sink``);
    cues are not shown and are ignored."""

    name = "web"

    def __init__(self, server: WebServer, encoder: FrameEncoder) -> None:
        self.server = server
        self.encoder = encoder
        self._errors = 0

    def submit(self, frame: Frame, at: float | None = None) -> None:
        server = self.server
        if not server.n_clients:           # nobody watching: no encoding
            server.count_submitted()
            return
        try:
            data = self.encoder.encode(frame.pose, frame.t, frame.face)
        except Exception as err:  # noqa: BLE001 - a bad frame must not stop the frame thread
            self._errors += 1
            if self._errors == 1:
                log.warning("web: cannot encode a frame: %s", err)
            server.count_submitted()
            return
        server.offer(self.encoder.index, data)

    def post(self, cue: Cue, at: float | None = None) -> None:
        """The page shows frames only."""

    def stats(self) -> WebStats:
        return self.server.stats(self.name)

    def close(self) -> None:
        """The server is the daemon's, closed after every performer's sinks."""


__all__ = ["WebServer", "WebSink", "WebStats"]

