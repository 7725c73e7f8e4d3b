"""live/web: the page the daemon serves (run --web), over real sockets and in
Debian's headless Chromium. The page is drawn by the vendored three.js and
three-vrm; the hand where three-vrm puts it is compared with the rig's own
forward kinematics of the poses the frame thread handed its sinks."""
from __future__ import annotations

import base64
import io
import socket
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, forward_kinematics
from live.body.rigs import load_rig
from live.body.spine import carried_joints, spread
from live.output.sink import Frame
from live.runtime.band import PerformerSetup
from live.runtime.daemon import Daemon, RunOptions
from live.web.files import served_files
from live.web.protocol import FrameEncoder, decode_frame, shown
from live.web.server import WebServer
from tests.support.avatar_files import AVATAR

pytestmark = pytest.mark.realtime

FPS = 60.0
TO_GLTF_V0 = np.array([-1.0, 1.0, -1.0])     # H-Anim -> a VRM 0.x file's axes (tests/test_three_vrm.py)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Recorder:
    """A sink beside the web one: the frames the frame thread handed out."""

    name = "recorder"

    def __init__(self) -> None:
        self.frames: dict[float, Pose] = {}

    def submit(self, frame: Frame, at: float | None = None) -> None:
        self.frames[frame.t] = frame.pose

    def post(self, cue, at=None) -> None:
        pass

    def stats(self):
        from live.output.sink import FeedStats
        return FeedStats(self.name, len(self.frames))

    def close(self) -> None:
        pass


def start_daemon(port: int, rig: str = str(AVATAR), max_clients: int = 8) -> Daemon:
    options = RunOptions(source="demo", loop=True, lookahead_s=1.0, fps=FPS, control=None,
                         web=("127.0.0.1", port), web_max_clients=max_clients,
                         setup=PerformerSetup(vmc=None, rig=rig))
    return Daemon(options, status=lambda line: None).start()


def raw_get(port: int, target: str) -> tuple[int, bytes]:
    """A GET of ``target`` exactly as written (no client normalises it)."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(f"GET {target} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode("latin-1"))
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


def ws_handshake(port: int, rcvbuf: int | None = None) -> socket.socket:
    """An open WebSocket, by hand, which then reads nothing at all."""
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.connect(("127.0.0.1", port))
    key = base64.b64encode(b"0123456789abcdef").decode()
    s.sendall(("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    assert head.startswith(b"HTTP/1.1 101"), head
    return s


# --- without a browser ----------------------------------------------------------------


@pytest.mark.network
def test_only_the_page_and_the_avatar_are_served(tmp_path: Path) -> None:
    rig = load_rig(AVATAR)
    encoder = FrameEncoder(rig, 0)
    show = shown(["solo"], ["/avatar/0.vrm"], [encoder], FPS)
    with WebServer("127.0.0.1", 0, show, [AVATAR]) as server:
        port = server.port
        assert raw_get(port, "/")[0] == 200
        assert raw_get(port, "/page.js")[0] == 200
        status, body = raw_get(port, "/avatar/0.vrm")
        assert status == 200 and body == AVATAR.read_bytes()
        assert raw_get(port, "/vendor/three-vrm/three-vrm.module.min.js")[0] == 200
        assert raw_get(port, "/vendor/three/LICENSE")[0] == 200
        secret = Path(__file__).resolve()
        for target in ["/../config.yaml", "/vendor/../../server.py", "/vendor/../page.js",
                       "/%2e%2e/%2e%2e/pyproject.toml", "/vendor/%2e%2e/page.js",
                       "/..%2fserver.py", "/%2E%2E%2F%2E%2E%2Fserver.py", "//etc/passwd",
                       "/etc/passwd", str(secret), "/" + str(secret), "/avatar/1.vrm",
                       "/avatar/../../data/avatar.vrm", "/avatar/0.vrm/..", "/server.py",
                       "/__init__.py", "/static/page.js", "/vendor/three/build/../../../files.py",
                       "/vendor\\..\\server.py", "http://127.0.0.1/../config.yaml"]:
            status, body = raw_get(port, target)
            assert status in (400, 404), (target, status)
            assert b"import" not in body and b"glTF" not in body, target
        assert server.stats().not_found >= 15
    # the table holds the package's page files and the one avatar, nothing else
    table = served_files([AVATAR])
    assert all(f.path.is_relative_to(Path("live/web/static").resolve()) or f.path == AVATAR.resolve()
               for f in table.values())


@pytest.mark.network
def test_the_frames_and_a_bounded_number_of_clients(tmp_path: Path) -> None:
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect
    rig = load_rig(AVATAR)
    encoder = FrameEncoder(rig, 0)
    show = shown(["solo"], ["/avatar/0.vrm"], [encoder], FPS)
    with WebServer("127.0.0.1", 0, show, [AVATAR], max_clients=2) as server:
        url = f"ws://127.0.0.1:{server.port}/ws"
        with connect(url) as a, connect(url) as b:
            assert '"bones"' in a.recv(5) and '"bones"' in b.recv(5)
            with connect(url) as c:
                with pytest.raises(ConnectionClosed) as closed:
                    c.recv(5)
                assert closed.value.rcvd.code == 1013
            pose = Pose(np.asarray(rig.offsets[0]), np.tile([0.0, 0.0, 0.0, 1.0], (len(rig.joints), 1)))
            server.offer(0, encoder.encode(pose, 1.5))
            index, seq, t, rows = decode_frame(a.recv(5))
            assert (index, t, rows.shape) == (0, 1.5, (len(encoder.bones) + 1, 7))
            assert decode_frame(b.recv(5))[2] == 1.5
        assert server.stats().refused == 1


@pytest.mark.network
def test_a_client_that_stops_reading_never_delays_the_frame_thread() -> None:
    """Frame lateness of one run, first with a reading page only, then with
    one more that stops reading (its socket buffers fill): the ratio."""
    from websockets.sync.client import connect
    port = free_port()
    daemon = start_daemon(port)
    stalled = None
    try:
        with connect(f"ws://127.0.0.1:{port}/ws") as reader:
            reader.recv(5)

            def phase(seconds: float) -> tuple[np.ndarray, int]:
                stats = daemon.clock.stats
                start, got = stats.frames, 0
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    reader.recv(5)
                    got += 1
                n = stats.frames - start
                return np.asarray(list(stats.errors)[-n:]) * 1e3, got

            time.sleep(1.0)
            calm, _ = phase(3.0)
            stalled = ws_handshake(port, rcvbuf=4096)
            stalled_late, got_stalled = phase(3.0)
            web = daemon.web.stats()
    finally:
        daemon.close()
        if stalled is not None:
            stalled.close()
    assert web.clients == 2 and web.dropped > 0          # the stalled one skipped frames
    assert got_stalled >= 0.9 * FPS * 3.0                # the reading one did not
    ratio_median = np.median(stalled_late) / max(np.median(calm), 1e-3)
    ratio_p99 = np.percentile(stalled_late, 99) / max(np.percentile(calm, 99), 1e-3)
    print(f"frame lateness median {np.median(calm):.3f} -> {np.median(stalled_late):.3f} ms "
          f"(x{ratio_median:.2f}), p99 {np.percentile(calm, 99):.3f} -> "
          f"{np.percentile(stalled_late, 99):.3f} ms (x{ratio_p99:.2f}); web dropped {web.dropped}")
    assert ratio_median < 1.5 and np.percentile(stalled_late, 99) < 5.0


def test_web_without_the_extra_is_one_line(monkeypatch, capsys) -> None:
    import importlib.util

    from live import cli
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "websockets" else real(name, *a))
    assert cli.main(["run", "--headless", "--web", "8765"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "live-motion[web]" in err[0]


# --- in Chromium ----------------------------------------------------------------------


def expected_hand(rig, poses: list[Pose]) -> np.ndarray:
    """The rig's FK of the right wrist in the VRM 0.x file's axes, what the
    avatar's Chest carries moved by the spine spread's shift (as
    tests/test_three_vrm.py)."""
    pose = Pose(np.stack([p.root_position for p in poses]), np.stack([p.rotations for p in poses]))
    pos, _ = forward_kinematics(rig, pose)
    pos = pos.copy()
    pos[..., carried_joints(rig), :] += spread(rig, pose)[2][..., None, :]
    return pos[:, rig.index("r_wrist"), :] * TO_GLTF_V0


def alpha_of(png: bytes) -> np.ndarray:
    image = Image.open(io.BytesIO(png))
    assert image.mode == "RGBA", image.mode
    return np.asarray(image)[..., 3]


@pytest.mark.display
@pytest.mark.network
def test_the_page_follows_the_stream_transparent_and_resumes(tmp_path: Path) -> None:
    from tests.support.web_browser import Browser
    port = free_port()
    daemon = start_daemon(port)
    recorder = Recorder()
    daemon.attach(recorder)
    browser = None
    try:
        browser = Browser(f"http://127.0.0.1:{port}/?record=2000", tmp_path / "page")
        browser.wait("window.liveMotion && window.liveMotion.ready && window.liveMotion.frames > 30",
                     120.0)
        assert browser.eval("window.liveMotion.avatars")[0]["metaVersion"] == "0"
        time.sleep(0.5)
        f0, t0 = browser.eval("window.liveMotion.frames"), time.monotonic()
        time.sleep(3.0)
        f1, t1 = browser.eval("window.liveMotion.frames"), time.monotonic()
        applied_fps = (f1 - f0) / (t1 - t0)
        samples = browser.eval("window.liveMotion.samples")
        png = browser.screenshot()
        (tmp_path / "page.png").write_bytes(png)
        browser.eval("window.liveMotion.reconnect()")
        browser.wait("window.liveMotion.reconnects === 1 && window.liveMotion.connected", 20.0)
        f2 = browser.eval("window.liveMotion.frames")
        time.sleep(1.0)
        resumed = browser.eval("window.liveMotion.frames") - f2
        errors = browser.eval("window.liveMotion.errors")
    finally:
        if browser is not None:
            browser.close()
        daemon.close()
    assert not errors
    print(f"applied {applied_fps:.1f} fps of {FPS:g}; {resumed} frames in the second after reconnecting")
    assert applied_fps >= 55.0
    assert resumed >= 45

    # the hand three-vrm drew follows the rig's FK of the frames the sinks were handed
    rig = daemon.stations[0].performer.rig
    samples = [s for s in samples if s["t"] in recorder.frames]
    assert len(samples) >= 150
    shown_hand = np.array([s["at"]["rightHand"] for s in samples])
    want = expected_hand(rig, [recorder.frames[s["t"]] for s in samples])
    moving = [a for a in range(3) if np.ptp(want[:, a]) > 0.02]
    assert moving, "the hand did not move"
    corr = [np.corrcoef(shown_hand[:, a], want[:, a])[0, 1] for a in moving]
    print(f"hand correlation {[round(c, 4) for c in corr]}, "
          f"max error {np.abs(shown_hand - want).max() * 1e3:.2f} mm over {len(samples)} frames")
    assert min(corr) >= 0.99
    assert np.abs(shown_hand - want).max() < 0.005

    # transparent for OBS: the corners are alpha 0, the avatar in the middle opaque
    alpha = alpha_of(png)
    h, w = alpha.shape
    corners = np.concatenate([alpha[:20, :20].ravel(), alpha[:20, -20:].ravel(),
                              alpha[-20:, :20].ravel(), alpha[-20:, -20:].ravel()])
    assert corners.max() == 0
    assert (alpha > 0).mean() > 0.02 and alpha[h // 4:3 * h // 4, w // 3:2 * w // 3].max() == 255


@pytest.mark.display
@pytest.mark.network
def test_four_pages_at_once_one_killed(tmp_path: Path) -> None:
    from tests.support.web_browser import Browser
    port = free_port()
    daemon = start_daemon(port)
    browsers: list[Browser] = []
    try:
        for k in range(4):
            browsers.append(Browser(f"http://127.0.0.1:{port}/?frame=upper&bg=00ff00",
                                    tmp_path / f"page{k}", size=(240, 180)))
        for b in browsers:
            b.wait("window.liveMotion && window.liveMotion.ready && window.liveMotion.frames > 30",
                   180.0)
        assert daemon.web.stats().clients == 4
        late0 = daemon.clock.stats.late
        browsers[0].kill()
        survivors = browsers[1:]
        time.sleep(0.5)
        start = [b.eval("window.liveMotion.frames") for b in survivors]
        t0 = time.monotonic()
        time.sleep(3.0)
        rates = [(b.eval("window.liveMotion.frames") - s) / (time.monotonic() - t0)
                 for b, s in zip(survivors, start, strict=True)]
        assert browsers[1].eval("window.liveMotion.background") == "#00ff00"
        web = daemon.web.stats()
        late = daemon.clock.stats.late - late0
    finally:
        for b in browsers:
            b.close()
        daemon.close()
    print(f"three survivors applied {[round(r, 1) for r in rates]} fps; "
          f"clients {web.clients}, frames late {late}")
    assert web.clients == 3
    assert min(rates) >= 45.0
    assert late <= 0.05 * 3.5 * FPS


def test_the_frame_message_is_the_vmc_rows() -> None:
    from live.output.vmc import VmcLayout, frame_values
    rig = load_rig(AVATAR)
    encoder = FrameEncoder(rig, 3)
    rng = np.random.default_rng(1)
    rot = Rotation.random(len(rig.joints), random_state=rng).as_quat()
    pose = Pose(np.asarray(rig.offsets[0]) + 0.01, rot)
    index, seq, t, rows = decode_frame(encoder.encode(pose, 2.25))
    assert (index, seq, t) == (3, 1, 2.25)
    want = frame_values(VmcLayout.for_rig(rig), pose.root_position, pose.rotations).astype(float)
    assert np.array_equal(rows, want)
    assert struct.unpack(">B", encoder.encode(pose, 0.0)[:1])[0] == 1
