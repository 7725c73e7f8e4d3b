"""live.output.vmc and live.output.osc_plain, checked with the tests' own OSC decoder
(tests/support/oscwire.py, not python-osc's), over a real UDP socket, and once with
liblo's ``oscdump``."""
from __future__ import annotations

import math
import shutil
import socket
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from live.body.rig import Pose, rest_pose
from live.body.rigs import load_rig
from live.body.rotations import quat_to_euler_zxy
from live.output.osc import osc_message, pack_bundles
from live.output.osc_plain import PlainOscEncoder
from live.output.sink import Frame
from live.output.sinks import VmcSink
from live.output.vmc import VmcEncoder, encode_frame, frame_values
from tests.support.oscwire import decode  # the independent OSC 1.0 decoder the tests share

AVATAR = Path(__file__).parent / "data" / "vrm" / "cryptovoxels.vrm"


@pytest.fixture(scope="module")
def rig():
    return load_rig("adult")


def random_pose(rig, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(len(rig.joints), 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return Pose(rig.offsets[0] + rng.normal(scale=0.05, size=3), q)


def bones_of(messages):
    return {a[0]: a[1:] for addr, _, a in messages if addr == "/VMC/Ext/Bone/Pos"}


# --- frames -----------------------------------------------------------------------

def test_frame_structure(rig):
    datagrams = VmcEncoder(rig).encode(random_pose(rig), 0.25)
    assert len(datagrams) >= 2 and all(len(d) <= 1200 for d in datagrams)
    assert all(d.startswith(b"#bundle\x00") for d in datagrams)
    messages = [m for d in datagrams for m in decode(d)]
    assert all("d" not in tags for _, tags, _ in messages)
    assert [m[0] for m in messages[:2]] == ["/VMC/Ext/OK", "/VMC/Ext/T"]
    assert messages[0][1:] == ("i", (1,)) and messages[1][2][0] == pytest.approx(0.25)
    root = [m for m in messages if m[0] == "/VMC/Ext/Root/Pos"]
    assert len(root) == 1 and root[0][1] == "sfffffff" and root[0][2][0] == "root"
    bones = bones_of(messages)
    mapped = {b for b in rig.unity_bones if b}
    assert set(bones) == mapped and len(mapped) == 17 + 30       # LOA1's bones and the fingers
    assert all(tags == "sfffffff" for addr, tags, _ in messages if addr == "/VMC/Ext/Bone/Pos")
    # Blend/Apply ends the frame, in the last bundle, once
    assert messages[-1][:2] == ("/VMC/Ext/Blend/Apply", "")
    assert sum(m[0] == "/VMC/Ext/Blend/Apply" for m in messages) == 1
    assert decode(datagrams[-1])[-1][0] == "/VMC/Ext/Blend/Apply"


def test_rest_positions_are_bone_local_and_nonzero(rig):
    bones = bones_of(decode_all(VmcEncoder(rig).encode(rest_pose(rig), 0.0)))
    index = {b: i for i, b in enumerate(rig.unity_bones) if b}
    for bone, values in bones.items():
        pos = np.array(values[:3])
        assert np.linalg.norm(pos) > 0.01, bone
        np.testing.assert_allclose(values[3:], (0, 0, 0, 1), atol=1e-7)
        j = index[bone]
        expected = rig.offsets[j] + (rig.offsets[0] if bone == "Hips" else 0.0)  # Hips carries the root
        np.testing.assert_allclose(pos, expected * (-1, 1, 1), atol=1e-6)
    assert bones["Hips"][1] == pytest.approx(0.97, abs=1e-6)  # the pelvis height, from the floor


def decode_all(datagrams):
    return [m for d in datagrams for m in decode(d)]


def test_unity_handedness_for_a_known_rotation(rig):
    pose = rest_pose(rig)
    rot = pose.rotations.copy()
    s = math.sin(math.radians(30) / 2)
    c = math.cos(math.radians(30) / 2)
    rot[rig.index("r_elbow")] = (0.0, 0.0, s, c)    # 30 deg about +Z (front), H-Anim
    rot[rig.index("l_shoulder")] = (0.0, s, 0.0, c)  # 30 deg about +Y (up)
    root = rig.offsets[0] + (0.1, 0.0, 0.2)
    bones = bones_of(messages := decode_all(VmcEncoder(rig).encode(Pose(root, rot), 0.0)))
    np.testing.assert_allclose(bones["RightLowerArm"][3:], (0, 0, -s, c), atol=1e-6)
    np.testing.assert_allclose(bones["LeftUpperArm"][3:], (0, -s, 0, c), atol=1e-6)
    np.testing.assert_allclose(bones["RightLowerArm"][:3], (0.29, 0, 0), atol=1e-6)  # x mirrored
    (root_msg,) = [a for addr, _, a in messages if addr == "/VMC/Ext/Root/Pos"]
    np.testing.assert_allclose(root_msg[1:4], (-0.1, 0.0, 0.2), atol=1e-6)  # displacement, x mirrored


def test_root_rotation_folds_into_hips(rig):
    pose = rest_pose(rig)
    rot = pose.rotations.copy()
    half = math.radians(90) / 2
    rot[0] = (0.0, math.sin(half), 0.0, math.cos(half))  # the root turns 90 deg left about +Y
    bones = bones_of(decode_all(VmcEncoder(rig).encode(Pose(pose.root_position, rot), 0.0)))
    # sacroiliac sits (0, 0.02, -0.01) from the root; turned 90 deg about +Y: (-0.01, 0.02, 0)
    np.testing.assert_allclose(bones["Hips"][:3], (0.01, 0.97, 0.0), atol=1e-6)
    np.testing.assert_allclose(bones["Hips"][3:], (0, -math.sin(half), 0, math.cos(half)), atol=1e-6)


def test_status_messages_are_periodic(rig):
    enc = VmcEncoder(rig, status_interval_s=1.0)
    pose = rest_pose(rig)

    def has_status(t):
        return any(m[0] == "/VMC/Ext/OK" for m in decode_all(enc.encode(pose, t)))

    assert [has_status(t) for t in (10.0, 10.016, 10.5, 11.0, 11.02, 12.01)] == \
        [True, False, False, True, False, True]


def test_unbundled_mode_sends_plain_messages(rig):
    bundled = decode_all(VmcEncoder(rig).encode(random_pose(rig), 1.0))
    plain = VmcEncoder(rig, bundled=False).encode(random_pose(rig), 1.0)
    assert not any(d.startswith(b"#bundle") for d in plain)
    assert [m for d in plain for m in decode(d)] == bundled


def test_non_finite_pose_never_reaches_the_wire(rig):
    pose = random_pose(rig)
    rot = pose.rotations.copy()
    rot[rig.index("r_wrist")] = np.nan
    messages = decode_all(VmcEncoder(rig).encode(Pose(np.array([np.nan, 1.0, 0.0]), rot), 0.0))
    values = [v for _, _, args in messages for v in args if isinstance(v, float)]
    assert all(math.isfinite(v) for v in values)
    assert bones_of(messages)["RightHand"][3:] == (0.0, 0.0, 0.0, 1.0)


def test_bundle_packing_respects_the_limit():
    messages = [osc_message("/a/b", *(float(i),) * k) for i, k in enumerate([3, 40, 1, 200, 5, 7])]
    for limit in (128, 300, 1200):
        out = pack_bundles(messages, limit)
        flat = [m for d in out for m in decode(d)]
        assert [m[0] for m in flat] == ["/a/b"] * len(messages)  # order kept, nothing lost
        assert all(len(d) <= limit or not d.startswith(b"#bundle") for d in out)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("name", ["adult", "child", "tall", "avatar"])
def test_frames_packed_once_are_the_messages_packed_each_time(name):
    """The encoders lay out a frame's packing once (FixedPacking); their bytes
    must be those of building every message from frame_values and packing
    them with pack_bundles, whatever the limit, the mode, and non-finite
    numbers, on every rig and on a VRM avatar's (its spine shared, its extra
    bones)."""
    rig = load_rig(AVATAR if name == "avatar" else name)
    layout = VmcEncoder(rig).layout
    poses = [random_pose(rig, seed) for seed in range(6)]
    rot = poses[1].rotations.copy()
    rot[0] = np.nan                                    # the root folded into Hips: rest then
    rot[rig.index("r_wrist"), 2] = np.inf
    poses.append(Pose(np.array([np.nan, 1.0, 0.0]), rot))
    poses.append(Pose(poses[2].root_position, np.full_like(rot, 1e300)))   # overflows float32
    for bundled in (True, False):
        for limit in (128, 300, 1200):
            enc = VmcEncoder(rig, bundled=bundled, bundle_limit=limit, status_interval_s=1.0)
            for k, pose in enumerate(poses):
                t = 0.4 * k - 1.0                      # a status frame now and then, T never negative
                status = k in (0, 3, 6)
                messages = _vmc_messages(layout, pose, t, status)
                expected = pack_bundles(messages, limit) if bundled else messages
                assert enc.encode(pose, t) == expected
                assert encode_frame(layout, pose.root_position, pose.rotations, t, status,
                                    bundled, limit) == expected
            for mode in ("quat", "euler", "both"):
                plain = PlainOscEncoder(rig.joints, rotation=mode, bundle=bundled, bundle_limit=limit)
                for pose in poses:
                    messages = _plain_messages(plain, pose)
                    expected = pack_bundles(messages, limit) if bundled else messages
                    assert plain.encode_pose(pose) == expected


def _vmc_messages(layout, pose, t, status):
    """A VMC frame built message by message (the module docstring's order)."""
    raw = frame_values(layout, pose.root_position, pose.rotations).tobytes()
    out = [osc_message("/VMC/Ext/OK", 1), osc_message("/VMC/Ext/T", max(t, 0.0))] if status else []
    out.append(layout.root_prefix + raw[:28])
    out += [prefix + raw[28 * i:28 * i + 28] for i, prefix in enumerate(layout.bone_prefixes, start=1)]
    return out + [osc_message("/VMC/Ext/Blend/Apply")]


def _plain_messages(enc, pose):
    """The plain scheme's frame built message by message, as docs/DESIGN.md describes it."""
    rot = np.asarray(pose.rotations, dtype=float)
    rot = np.where(np.isfinite(rot).all(axis=1, keepdims=True), rot, (0.0, 0.0, 0.0, 1.0))
    root = np.nan_to_num(np.asarray(pose.root_position, dtype=float))
    out = [osc_message(f"{enc.prefix}/root", *map(float, root.astype(np.float32)))]
    if enc.rotation in ("quat", "both"):
        out += [osc_message(f"{enc.prefix}/joint/{j}", *map(float, q.astype(np.float32)))
                for j, q in zip(enc.joints, rot, strict=True)]
    if enc.rotation in ("euler", "both"):
        out += [osc_message(f"{enc.prefix}/euler/{j}", *map(float, e.astype(np.float32)))
                for j, e in zip(enc.joints, quat_to_euler_zxy(rot), strict=True)]
    return out


def test_encode_time(rig):
    """Against python-osc building the same messages in the same run (a ratio:
    the machine's load cancels): the hand-packed frame must stay cheaper."""
    from pythonosc.osc_message_builder import OscMessageBuilder
    enc = VmcEncoder(rig)
    poses = [random_pose(rig, seed) for seed in range(50)]
    frames = [[m for d in enc.encode(p, 0.0) for m in decode(d)] for p in poses]

    def ours(i):
        enc.encode(poses[i % 50], i / 60)

    def theirs(i):
        for address, _, args in frames[i % 50]:
            b = OscMessageBuilder(address)
            for a in args:
                b.add_arg(a, "f" if isinstance(a, float) else "s" if isinstance(a, str) else "i")
            b.build()
    times = {"ours": [], "theirs": []}
    for i in range(1500):
        for name, fn in (("ours", ours), ("theirs", theirs)):
            t0 = time.perf_counter()
            fn(i)
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"\nVMC encode per frame: median {med['ours'] * 1e6:.1f} us "
          f"(python-osc, message by message: {med['theirs'] * 1e6:.1f} us)")
    assert med["ours"] < 0.5 * med["theirs"]


# --- over UDP ----------------------------------------------------------------------

@pytest.mark.realtime
def test_vmc_sink_over_udp(rig):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with VmcSink(rig, "127.0.0.1", rx.getsockname()[1]) as sink:
            sink.submit(Frame(random_pose(rig, 3), 0.5, 0.5))
            received = []
            while not received or received[-1][0] != "/VMC/Ext/Blend/Apply":
                data = rx.recv(65536)
                assert len(data) <= 1200
                received += decode(data)
        assert set(bones_of(received)) == {b for b in rig.unity_bones if b}
        assert sink.stats().sent == 1 and sink.stats().refused == 0


@pytest.mark.network
@pytest.mark.skipif(shutil.which("oscdump") is None, reason="oscdump (liblo-tools) not installed")
def test_oscdump_reads_our_bundles(rig):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    dump = subprocess.Popen(["oscdump", "-L", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        time.sleep(0.5)  # let it bind
        with VmcSink(rig, "127.0.0.1", port) as sink:
            sink.submit(Frame(rest_pose(rig), 1.5, 1.5))
            time.sleep(0.3)
    finally:
        dump.terminate()
        text = dump.communicate(timeout=5)[0]
    lines = [line for line in text.splitlines() if "/VMC/Ext/Bone/Pos" in line]
    assert len(lines) == 17 + 30, text          # LOA1's bones and the fingers
    assert any('sfffffff "RightLowerArm" 0.290000 0.000000 0.000000' in line for line in lines), text
    assert "/VMC/Ext/Root/Pos sfffffff \"root\"" in text and "/VMC/Ext/Blend/Apply" in text
    assert "/VMC/Ext/OK i 1" in text and "/VMC/Ext/T f 1.5" in text


# --- the plain scheme ----------------------------------------------------------------

def test_plain_osc_frame(rig):
    pose = random_pose(rig, 5)
    enc = PlainOscEncoder(rig.joints)
    messages = decode_all(enc.encode_pose(pose, positions={"r_wrist": (0.1, 1.4, 0.3)}))
    by_addr = {a: (tags, args) for a, tags, args in messages}
    assert by_addr["/live/root"][0] == "fff"
    for i, joint in enumerate(rig.joints):
        tags, q = by_addr[f"/live/joint/{joint}"]
        assert tags == "ffff"
        np.testing.assert_allclose(q, pose.rotations[i], atol=1e-6)
        tags, euler = by_addr[f"/live/euler/{joint}"]
        assert tags == "fff" and all(-180.0 <= v <= 180.0 for v in euler)
    np.testing.assert_allclose(by_addr["/live/pos/r_wrist"][1], (0.1, 1.4, 0.3), atol=1e-6)
    assert all("d" not in tags for _, tags, _ in messages)


def test_euler_is_bvh_order():
    from scipy.spatial.transform import Rotation
    q = Rotation.random(200, random_state=7).as_quat()
    x, y, z = quat_to_euler_zxy(q).T
    back = Rotation.from_euler("ZXY", np.stack([z, x, y], axis=1), degrees=True)
    assert np.abs((back.inv() * Rotation.from_quat(q)).magnitude()).max() < 1e-9


def test_plain_osc_events_and_bundles(rig):
    enc = PlainOscEncoder(rig.joints, prefix="/show/avatar", rotation="euler", bundle=True)
    assert decode(enc.note(64, 100, 0.5)) == [("/show/avatar/note", "iif", (64, 100, 0.5))]
    assert decode(enc.beat(7)) == [("/show/avatar/beat", "i", (7,))]
    assert decode(enc.segment(3, 12, 2.0)) == [("/show/avatar/segment", "iif", (3, 12, 2.0))]
    assert decode(enc.tempo(72.0)) == [("/show/avatar/tempo", "f", (72.0,))]
    out = enc.encode_pose(rest_pose(rig))
    assert all(d.startswith(b"#bundle") and len(d) <= 1200 for d in out)
    assert not any("/joint/" in m[0] for m in decode_all(out))
    with pytest.raises(ValueError, match="prefix"):
        PlainOscEncoder(rig.joints, prefix="live")
