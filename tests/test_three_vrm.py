"""A real VRM runtime as the VMC peer: three.js + @pixiv/three-vrm (versions
pinned in tests/support/three_vrm/package-lock.json, installed by tests/setup.sh) in
Debian's headless Chromium. The page loads the test avatar and follows our
VMC datagrams through an OSC-to-WebSocket bridge (tests/support/three_vrm_bridge.py),
applying them as docs/RECEIVERS.md says. It reports where three-vrm put the
avatar's bones, compared here with the rig's own forward kinematics, and the
weights its expressionManager holds after each frame's Blend/Val, compared
with the face the stream sent (the avatar: the test one with made-up face
morph targets and their expressions, tests/support/avatar_files.py)."""
from __future__ import annotations

import base64
import dataclasses
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.body.spine import carried_joints, spread
from live.motion.face import NEUTRAL, Face
from live.motion.params import MotionParams
from live.motion.planner import plan_song
from live.output.blend import FaceLayout, face_messages, with_face
from live.output.vmc import VmcLayout, encode_frame
from live.render.offline import frame_times, plan_faces, render_plan
from tests.support.avatar_files import vrm1_copy, with_face_morphs
from tests.support.motion_support import config
from tests.support.motion_support import song as demo_song
from tests.support.three_vrm_bridge import PeerBridge

pytestmark = pytest.mark.realtime

PEER = Path(__file__).parent / "support" / "three_vrm"
FPS = 60.0
TRACKED = {"rightUpperArm": "r_shoulder", "rightHand": "r_wrist", "leftHand": "l_wrist",
           "head": "skullbase"}
HEAD_TOP = np.array([0.0, 0.2, 0.0])      # the page's point 20 cm above the head
TO_GLTF = {"0": np.array([-1.0, 1.0, -1.0]), "1": np.array([1.0, 1.0, 1.0])}
FRONT = {"0": np.array([0.0, 0.0, -1.0]), "1": np.array([0.0, 0.0, 1.0])}


def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    assert path, "chromium is missing: run tests/setup.sh"
    assert (PEER / "node_modules" / "@pixiv" / "three-vrm").is_dir(), \
        "three-vrm is missing: run tests/setup.sh (npm ci in tests/support/three_vrm)"
    return path


def known_poses(rig) -> dict[str, Pose]:
    """Right arm forward, right arm up, head nodded down 30 degrees."""
    def posed(joint: str, rotvec) -> Pose:
        pose = rest_pose(rig)
        rot = pose.rotations.copy()
        rot[rig.index(joint)] = Rotation.from_rotvec(rotvec).as_quat()
        return Pose(pose.root_position, rot)

    # H-Anim: the right arm rests along -X; +90 deg about +Y turns it to +Z
    # (the front), -90 deg about +Z turns it up; +X tips the head forward.
    return {"rest": rest_pose(rig),
            "arm_forward": posed("r_shoulder", [0.0, np.pi / 2, 0.0]),
            "arm_up": posed("r_shoulder", [0.0, 0.0, -np.pi / 2]),
            "head_down": posed("skullbase", [np.radians(30.0), 0.0, 0.0])}


def demo_frames(rig, start_s: float, seconds: float) -> tuple[Pose, list[Face]]:
    """The demo's poses and faces from ``start_s`` on. The faces breathe not:
    the breath's chest lift would move the tracked head and hands off the
    rig's FK, which this test compares against (tests/test_face.py checks it)."""
    song, segments = demo_song("demo")
    params = MotionParams.from_config(config(), None)
    plan = plan_song(segments, rig, params)
    times = frame_times(song.duration_s, FPS)
    times = times[(times >= start_s) & (times < start_s + seconds)]
    faces = plan_faces(plan, segments, rig, times, params.variation_seed)
    return render_plan(plan, rig, times).pose, [
        dataclasses.replace(Face(*(float(v) for v in row)), breath=0.0) for row in faces]


def expected(rig, pose: Pose, version: str) -> dict[str, np.ndarray]:
    """The rig's FK of the tracked points, in the VRM's glTF axes (the page's
    world); what the avatar's Chest carries moved by the spine spread's shift
    (live/body/spine.py: the stream shares the Spine's bend with Chest)."""
    pos, rot = forward_kinematics(rig, pose)
    pos = pos.copy()
    pos[..., carried_joints(rig), :] += spread(rig, pose)[2][..., None, :]
    out = {bone: pos[..., rig.index(j), :] * TO_GLTF[version] for bone, j in TRACKED.items()}
    head = rig.index("skullbase")
    flat = Rotation.from_quat(rot[..., head, :].reshape(-1, 4)).apply(HEAD_TOP)
    out["headTop"] = (pos[..., head, :] + flat.reshape(pos[..., head, :].shape)) * TO_GLTF[version]
    return out


def run_peer(vrm: Path, rig, frames: list[Pose], faces: list[Face], tmp_path: Path) -> dict:
    """Stream ``frames`` with their ``faces`` at 60 fps to three-vrm; its
    report, frames keyed by T."""
    bridge = PeerBridge({"www": PEER / "www", "node_modules": PEER / "node_modules"}, vrm).start()
    url = f"http://127.0.0.1:{bridge.http_port}/www/index.html?vrm=/avatar.vrm"
    log = open(tmp_path / "chromium.log", "w")  # noqa: SIM115 - closed below
    browser = subprocess.Popen(
        [chromium(), "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
         f"--user-data-dir={tmp_path / 'profile'}", "--remote-debugging-port=0", url],
        stdout=subprocess.DEVNULL, stderr=log, start_new_session=True)
    try:
        assert bridge.wait_for("ready", 120.0), "the page never connected"
        layout, face_layout = VmcLayout.for_rig(rig), FaceLayout.for_rig(rig)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            start = time.perf_counter()
            for k, (pose, face) in enumerate(zip(frames, faces, strict=True)):
                body = encode_frame(layout, pose.root_position, pose.rotations, k / FPS,
                                    status=True)   # T in every frame: the page tags frames by it
                for d in with_face(body, face_messages(face_layout, face, pose.rotations)):
                    tx.sendto(d, ("127.0.0.1", bridge.udp_port))
                time.sleep(max(0.0, start + (k + 1) / FPS - time.perf_counter()))
        time.sleep(0.5)
        bridge.close_socket()
        report = bridge.wait_for("result", 60.0)
        assert report, "the page sent no result"
        return report[0]
    finally:
        os.killpg(browser.pid, signal.SIGTERM)
        try:
            browser.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(browser.pid, signal.SIGKILL)
            browser.wait(5)
        log.close()
        bridge.stop()


def got_face(report: dict) -> dict[int, dict[str, float]]:
    """The page's expression weights after each frame, keyed by frame number."""
    return {round(f["t"] * FPS): f["expr"] for f in report["frames"]}


@pytest.mark.display
@pytest.mark.network
@pytest.mark.parametrize("version", ["0", "1"])
def test_three_vrm_follows_the_stream(tmp_path: Path, version: str) -> None:
    vrm = with_face_morphs(tmp_path)
    vrm = vrm if version == "0" else vrm1_copy(tmp_path, source=vrm)
    rig = load_rig(vrm)
    hold = 20                                   # frames each known pose is held
    poses = known_poses(rig)
    demo, demo_faces = demo_frames(rig, 4.0, 6.0)
    frames = [p for p in poses.values() for _ in range(hold)]
    frames += [demo.frame(i) for i in range(len(demo))]
    faces = [NEUTRAL] * (len(frames) - len(demo)) + demo_faces
    report = run_peer(vrm, rig, frames, faces, tmp_path)
    assert report["metaVersion"] == version and report["decodeErrors"] == 0
    got = {round(f["t"] * FPS): f["at"] for f in report["frames"]}
    assert len(got) >= 0.99 * len(frames)       # loopback UDP at 60 fps: next to no loss

    # Known poses, on the frame each was last held: where the rig says, and
    # the right way round (no left-right or up-down mirror).
    for k, (name, pose) in enumerate(poses.items()):
        at = {b: np.array(v) for b, v in got[(k + 1) * hold - 1].items()}
        want = expected(rig, pose, version)
        for bone, p in want.items():
            assert np.linalg.norm(at[bone] - p) < 0.005, (name, bone, at[bone], p)
        arm = at["rightHand"] - at["rightUpperArm"]
        arm /= np.linalg.norm(arm)
        head = (at["headTop"] - at["head"]) / np.linalg.norm(at["headTop"] - at["head"])
        if name == "arm_forward":
            assert arm @ FRONT[version] > 0.95
        elif name == "arm_up":
            assert arm[1] > 0.95
        elif name == "head_down":
            assert head @ FRONT[version] > 0.45 and head[1] < 0.9
        else:
            assert abs(arm[1]) < 0.1 and head[1] > 0.99
            assert at["rightHand"][0] * (1 if version == "0" else -1) > 0.3  # the right is the avatar's right

    # The conducting right hand follows the rig's forward kinematics.
    base = len(poses) * hold
    idx = [k for k in range(len(demo)) if base + k in got]
    shown = np.array([got[base + k]["rightHand"] for k in idx])
    want = expected(rig, Pose(demo.root_position[idx], demo.rotations[idx]), version)["rightHand"]
    for axis in (0, 1):
        assert np.corrcoef(shown[:, axis], want[:, axis])[0, 1] > 0.98
    assert np.abs(shown - want).max() < 0.005

    # The face: the expressionManager holds each frame's Blend/Val (VRM 0.x
    # names, mapped to three-vrm's), blinks shut at 1, expressions moving.
    sent = {"blink": [f.blink for f in faces], "happy": [f.joy for f in faces],
            "sad": [f.sorrow for f in faces], "relaxed": [f.fun for f in faces]}
    held = got_face(report)
    keys = sorted(k for k in held if k < len(frames))
    for name, values in sent.items():
        page = np.array([held[k][name] for k in keys])
        assert np.abs(page - np.float32(values)[keys]).max() < 1e-6, name
    blink = np.array([held[k]["blink"] for k in keys])
    assert blink.max() == 1.0 and (blink == 1.0).sum() >= 2
    assert np.ptp([held[k]["sad"] for k in keys]) > 0.02
    for label, data in report["shots"].items():
        png = base64.b64decode(data.split(",", 1)[1])
        assert png.startswith(b"\x89PNG")
        (tmp_path / f"three-vrm-{version}-{label}.png").write_bytes(png)
