"""An OSC-to-WebSocket bridge and static server for the three-vrm peer page:
VMC datagrams arriving on a UDP port go to the page, one binary WebSocket
message each; the page posts its readiness, errors and results back."""
from __future__ import annotations

import base64
import hashlib
import json
import socket
import struct
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

_WS_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
_TYPES = {".html": "text/html", ".js": "text/javascript", ".vrm": "model/gltf-binary",
          ".json": "application/json"}


class PeerBridge:
    def __init__(self, roots: dict[str, Path], vrm: Path) -> None:
        self.roots, self.vrm = roots, vrm
        self.posted: dict[str, list] = {"ready": [], "result": [], "error": []}
        self.posted_event = threading.Condition()
        self._ws: socket.socket | None = None
        self._ws_lock = threading.Lock()
        self._closed = threading.Event()
        self.forwarded = 0
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.udp.settimeout(0.1)
        self.udp_port = self.udp.getsockname()[1]
        bridge = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:
                pass

            def do_GET(self) -> None:
                path = self.path.split("?")[0]
                if path == "/ws":
                    return bridge._upgrade(self)
                if path == "/avatar.vrm":
                    file = bridge.vrm
                else:
                    top, _, rest = path.lstrip("/").partition("/")
                    root = bridge.roots.get(top)
                    file = (root / rest).resolve() if root else None
                    if file is None or root.resolve() not in file.parents:
                        file = None
                if file is None or not file.is_file():
                    self.send_error(404)
                    return
                data = file.read_bytes()
                self.send_response(200)
                self.send_header("Content-Type", _TYPES.get(file.suffix, "application/octet-stream"))
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def do_POST(self) -> None:
                body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
                kind = self.path.strip("/")
                self.send_response(204)
                self.end_headers()
                with bridge.posted_event:
                    bridge.posted.setdefault(kind, []).append(json.loads(body or b"null"))
                    bridge.posted_event.notify_all()

        self.http = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.http.daemon_threads = True
        self.http_port = self.http.server_address[1]
        self._threads = [threading.Thread(target=self.http.serve_forever, daemon=True),
                         threading.Thread(target=self._relay, daemon=True)]

    def start(self) -> PeerBridge:
        for t in self._threads:
            t.start()
        return self

    def _upgrade(self, handler: BaseHTTPRequestHandler) -> None:
        key = handler.headers["Sec-WebSocket-Key"].encode()
        accept = base64.b64encode(hashlib.sha1(key + _WS_GUID).digest()).decode()
        handler.send_response(101)
        handler.send_header("Upgrade", "websocket")
        handler.send_header("Connection", "Upgrade")
        handler.send_header("Sec-WebSocket-Accept", accept)
        handler.end_headers()
        handler.wfile.flush()
        with self._ws_lock:
            self._ws = handler.connection
        self._closed.wait()          # hold the connection open until close_socket()
        handler.close_connection = True

    def _send_ws(self, payload: bytes, opcode: int = 0x2) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        head += bytes([n]) if n < 126 else (b"\x7e" + struct.pack(">H", n) if n < 65536
                                            else b"\x7f" + struct.pack(">Q", n))
        with self._ws_lock:
            if self._ws is not None:
                self._ws.sendall(head + payload)

    def _relay(self) -> None:
        while not self._closed.is_set():
            try:
                data = self.udp.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            self._send_ws(data)
            self.forwarded += 1

    def wait_for(self, kind: str, timeout: float) -> list:
        with self.posted_event:
            self.posted_event.wait_for(lambda: self.posted[kind] or self.posted["error"], timeout)
            if self.posted["error"]:
                raise AssertionError(f"the page failed: {self.posted['error']}")
            return self.posted[kind]

    def close_socket(self) -> None:
        """Close the WebSocket: the page then reports its results."""
        self._send_ws(b"\x03\xe8", opcode=0x8)
        self._closed.set()

    def stop(self) -> None:
        self._closed.set()
        self.http.shutdown()
        self.http.server_close()
        self.udp.close()
