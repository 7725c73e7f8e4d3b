"""The VRM avatar skinned by the rig's pose: the maths on the CPU (a vertex
bound to one bone moves with it, VRM 0.x and 1.0 agree, bad files are one
line), then drawn for real with headless EGL (the GPU's skinning lands where
the CPU's does, a raised right arm shows up where it should, the avatar is
upright and faces the camera, its base colour and texture are drawn), and a
``render --frames`` of a song with ``--rig`` the VRM."""
from __future__ import annotations

import copy
import ctypes
import io
import logging
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.rig import Pose, forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.body.skin import SkinError, joint_deltas, joint_matrices, load_skinned, skin_vertices
from live.body.spine import carried_joints, spread
from live.view import OrbitCamera, ViewState
from live.view.demo import raised_arm_pose
from live.view.theme import Theme
from tests.support.avatar_files import AVATAR, read_glb, vrm1_copy, write_glb

W, H = 320, 240
THEME = Theme()
TO_HANIM = np.array([-1.0, 1.0, -1.0])          # VRM 0.x faces -Z: half a turn about Y
MAGENTA = (0.85, 0.25, 0.85, 1.0)


@pytest.fixture(scope="module")
def avatar():
    return load_rig(AVATAR), load_skinned(AVATAR)


def edited(tmp_path: Path, change, name: str) -> Path:
    doc, blob = read_glb(AVATAR)
    doc = copy.deepcopy(doc)
    blob = change(doc, blob) or blob
    return write_glb(tmp_path / name, doc, blob)


def coloured(doc: dict, _blob: bytes) -> None:
    """The avatar in one flat colour no part of the view has, and no glow."""
    for m in doc["materials"]:
        m["pbrMetallicRoughness"]["baseColorFactor"] = list(MAGENTA)
        m["emissiveFactor"] = [0.0, 0.0, 0.0]


def textured(rgb: tuple[int, int, int]):
    """A copy whose base colour comes from an embedded 4x4 PNG of one colour."""
    def change(doc: dict, blob: bytes) -> bytes:
        from PIL import Image
        png = io.BytesIO()
        Image.new("RGB", (4, 4), rgb).save(png, "PNG")
        blob += b"\x00" * (-len(blob) % 4)
        doc["bufferViews"].append({"buffer": 0, "byteOffset": len(blob),
                                   "byteLength": len(png.getvalue())})
        doc["buffers"][0]["byteLength"] = len(blob) + len(png.getvalue())
        doc["images"] = [{"bufferView": len(doc["bufferViews"]) - 1, "mimeType": "image/png"}]
        doc["samplers"] = [{"wrapS": 10497, "wrapT": 10497}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        for m in doc["materials"]:
            m["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
            m["emissiveFactor"] = [0.0, 0.0, 0.0]
        return blob + png.getvalue()
    return change


def single_bone_vertices(model, joint: int, min_weight: float = 0.999) -> tuple[int, np.ndarray]:
    """(primitive index, vertex indices) of vertices bound wholly to slots that
    the rig joint ``joint`` drives."""
    driven = np.flatnonzero(model.driver == joint)
    for k, prim in enumerate(model.primitives):
        full = (prim.weights[:, 0] >= min_weight) & np.isin(prim.slots[:, 0], driven)
        if full.sum() > 10:
            return k, np.flatnonzero(full)
    raise AssertionError(f"no vertex bound to joint {joint} alone")


def random_pose(rig, seed: int) -> Pose:
    rng = np.random.default_rng(seed)
    rot = Rotation.from_rotvec(rng.normal(scale=0.5, size=(len(rig), 3))).as_quat()
    return Pose(rig.offsets[0] + rng.normal(scale=0.05, size=3), rot)


# --- the maths, on the CPU ----------------------------------------------------

def test_every_primitive_is_read_with_its_skin(avatar) -> None:
    rig, model = avatar
    doc, _ = read_glb(AVATAR)
    assert len(model.primitives) == sum(len(m["primitives"]) for m in doc["meshes"])
    prim = model.primitives[0]
    pos = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    assert len(prim.positions) == pos["count"]
    assert np.allclose(prim.positions.min(axis=0), pos["min"], atol=1e-6)
    assert np.allclose(prim.weights.sum(axis=1), 1.0, atol=1e-5)
    assert len(model.bind) == len(doc["skins"][0]["joints"])
    # the right hand's fingers follow the rig's finger joints (LOA2's, the
    # thumb and a distal the humanoid leaves out found in the skeleton), the neck its spine
    names = {n["name"]: i for i, n in enumerate(doc["nodes"])}
    by_node = dict(zip(model.slot_nodes, model.driver, strict=True))
    assert by_node[names["IndexFinger2_R"]] == rig.index("r_index2")
    assert by_node[names["IndexFinger3_R"]] == rig.index("r_index3")
    assert by_node[names["Thumb1_R"]] == rig.index("r_thumb2")
    assert by_node[names["Neck"]] == rig.index("vl5")
    assert by_node[names["Right elbow"]] == rig.index("r_elbow")


def test_the_rest_pose_is_the_files_own_mesh(avatar) -> None:
    rig, model = avatar
    assert np.allclose(joint_deltas(rig, rest_pose(rig)), np.eye(4), atol=1e-12)
    prim = model.primitives[0]
    rest = skin_vertices(prim, joint_matrices(model, rig, rest_pose(rig)))
    # the file's bind pose is its node rest pose but for the exporter's few degrees
    # on limbs and fingers (M0 @ IBM is not quite the identity): under a centimetre
    assert np.linalg.norm(rest - prim.positions * TO_HANIM, axis=1).max() < 0.01
    assert rest[:, 1].max() - rest[:, 1].min() == pytest.approx(rig.height, abs=0.01)


@pytest.mark.parametrize("joint", ["r_elbow", "r_wrist", "skullbase", "l_knee"])
def test_a_vertex_bound_to_one_bone_moves_with_it(avatar, joint: str) -> None:
    rig, model = avatar
    j = rig.index(joint)
    k, verts = single_bone_vertices(model, j)
    prim = model.primitives[k]
    rest = skin_vertices(prim, joint_matrices(model, rig, rest_pose(rig)))[verts]
    carried = j in carried_joints(rig)      # above the spread spine: moved by its shift
    for pose in (raised_arm_pose(rig), random_pose(rig, 1), random_pose(rig, 2)):
        fk = forward_kinematics(rig, pose)
        turn = Rotation.from_quat(fk.rotations[j])
        want = fk.positions[j] + turn.apply(rest - rig.rest_positions[j])
        want += spread(rig, pose)[2] if carried else 0.0
        got = skin_vertices(prim, joint_matrices(model, rig, pose))[verts]
        assert np.abs(got - want).max() < 1e-5


def test_vectorised_skinning_equals_a_per_vertex_sum(avatar) -> None:
    rig, model = avatar
    prim = model.primitives[0]
    mats = joint_matrices(model, rig, random_pose(rig, 3)).astype(np.float64)
    rng = np.random.default_rng(0)
    picked = rng.choice(len(prim.positions), 25, replace=False)
    fast = skin_vertices(prim, mats)[picked]
    for row, v in zip(fast, picked, strict=True):
        p = np.r_[prim.positions[v], 1.0]
        slow = sum(prim.weights[v, i] * (mats[prim.slots[v, i]] @ p) for i in range(4))
        assert np.allclose(row, slow[:3], atol=1e-6)


def test_vrm1_and_vrm0_skin_to_the_same_body(tmp_path, avatar) -> None:
    """The 1.0 copy faces +Z in glTF, the 0.x file -Z: in the rig's axes both
    bodies are the same, in every pose."""
    rig0, model0 = avatar
    path = vrm1_copy(tmp_path)
    rig1, model1 = load_rig(path), load_skinned(path)
    assert model1.version == "1.0"
    for seed in (4, 5):
        pose = random_pose(rig0, seed)
        a = skin_vertices(model0.primitives[0], joint_matrices(model0, rig0, pose))
        b = skin_vertices(model1.primitives[0], joint_matrices(model1, rig1, pose))
        assert np.abs(a - b).max() < 1e-4


def one_line(path: Path) -> str:
    with pytest.raises(SkinError) as info:
        load_skinned(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def test_a_mesh_without_skin_data_is_one_line(tmp_path) -> None:
    def unskinned(doc, _blob):
        for n in doc["nodes"]:
            n.pop("skin", None)
    assert "no mesh has skin data" in one_line(edited(tmp_path, unskinned, "rigid.vrm"))

    def no_weights(doc, _blob):
        del doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    assert "no JOINTS_0/WEIGHTS_0" in one_line(edited(tmp_path, no_weights, "noweights.vrm"))

    def cut_view(doc, _blob):
        doc["bufferViews"][0]["byteLength"] = 10**7
    assert "past the binary chunk" in one_line(edited(tmp_path, cut_view, "cut.vrm"))


# --- drawn, with headless EGL ---------------------------------------------------

@pytest.fixture(scope="module")
def offscreen():
    from live.view.offscreen import Offscreen
    with Offscreen(W, H, samples=0, hud=False) as off:
        yield off


def chroma(rgb) -> np.ndarray:
    c = np.asarray(rgb, dtype=float)
    return c / np.maximum(c.sum(axis=-1, keepdims=True), 1e-9)


def mask_of(img: np.ndarray, colour, tol: float = 0.03) -> np.ndarray:
    """Pixels of ``colour`` under any light: its chromaticity, bright enough."""
    return (img.max(axis=-1) > 40) & (np.abs(chroma(img) - chroma(colour[:3])).max(axis=-1) < tol)


def front(rig) -> OrbitCamera:
    cam = OrbitCamera.framing(rig)
    cam.yaw = 0.0            # straight in front: the avatar's right is the image's left
    return cam


@pytest.fixture(scope="module")
def magenta(tmp_path_factory):
    path = edited(tmp_path_factory.mktemp("vrm"), coloured, "magenta.vrm")
    return load_rig(path)


@pytest.mark.display
def test_the_uploaded_joint_matrices_are_the_cpus(offscreen, avatar) -> None:
    from pyglet import gl
    rig, model = avatar
    pose = random_pose(rig, 6)
    offscreen.render(ViewState(rig=rig, pose=pose), front(rig))
    drawer = offscreen.scene.avatar(rig)
    assert drawer is not None
    want = joint_matrices(model, rig, pose)
    assert np.array_equal(drawer.last_matrices, want)
    back = np.empty((len(want), 4, 4), dtype=np.float32)     # the texture, read back
    gl.glBindTexture(gl.GL_TEXTURE_2D, drawer.joints)
    gl.glGetTexImage(gl.GL_TEXTURE_2D, 0, gl.GL_RGBA, gl.GL_FLOAT,
                     back.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
    assert np.array_equal(back.transpose(0, 2, 1), want)


@pytest.mark.display
def test_the_gpu_draws_the_body_where_cpu_skinning_puts_it(offscreen, magenta) -> None:
    rig = magenta
    model = load_skinned(rig.source)
    cam = front(rig)
    for pose in (raised_arm_pose(rig), random_pose(rig, 8)):
        img = offscreen.render(ViewState(rig=rig, pose=pose), cam)
        mask = mask_of(img, MAGENTA)
        pts = skin_vertices(model.primitives[0], joint_matrices(model, rig, pose))
        xy = np.round(cam.project(pts, W, H)).astype(int)
        inside = (xy[:, 0] >= 0) & (xy[:, 0] < W) & (xy[:, 1] >= 0) & (xy[:, 1] < H)
        xy = xy[inside]
        near = np.zeros_like(mask)        # a vertex sits on an edge: allow one pixel
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                near |= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
        assert near[xy[:, 1], xy[:, 0]].mean() > 0.97
        ys, xs = np.nonzero(mask)
        assert abs(xs.min() - xy[:, 0].min()) <= 2 and abs(xs.max() - xy[:, 0].max()) <= 2
        assert abs(ys.min() - xy[:, 1].min()) <= 2 and abs(ys.max() - xy[:, 1].max()) <= 2


@pytest.mark.display
def test_a_raised_right_arm_is_drawn_up_on_the_image_left(offscreen, magenta) -> None:
    rig = magenta
    cam = front(rig)
    rest = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig)), cam)
    pose = raised_arm_pose(rig, 80.0)
    raised = offscreen.render(ViewState(rig=rig, pose=pose), cam)
    fk = forward_kinematics(rig, pose)
    hand = cam.project(fk.positions[rig.index("r_wrist")] + Rotation.from_quat(
        fk.rotations[rig.index("r_wrist")]).apply(0.5 * np.asarray(rig.end_sites[rig.index("r_wrist")])),
        W, H)[0]
    ys, xs = np.mgrid[-2:3, -2:3]
    patch = (int(round(hand[1])) + ys, int(round(hand[0])) + xs)
    assert mask_of(raised, MAGENTA)[patch].mean() > 0.5          # the hand is there
    assert not mask_of(rest, MAGENTA)[patch].any()                # and not at rest
    head_x = cam.project(rig.rest_positions[rig.index("skullbase")], W, H)[0, 0]
    assert hand[0] < head_x - 10      # the avatar's right is the viewer's left: it faces us
    diff = mask_of(rest, MAGENTA) != mask_of(raised, MAGENTA)
    assert diff[:, :int(head_x)].sum() > 20 * diff[:, int(head_x) + 5:].sum() + 100
    # no capsule figure: none of its arm colours
    assert not mask_of(raised, THEME.right).any() and not mask_of(raised, THEME.left).any()


@pytest.mark.display
def test_the_avatar_is_upright_head_above_hips(offscreen, magenta) -> None:
    rig = magenta
    for yaw in (0.0, math.radians(90.0)):
        cam = front(rig)
        cam.yaw = yaw
        img = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig)), cam)
        mask = mask_of(img, MAGENTA)
        rows = np.flatnonzero(mask.any(axis=1))
        top_of_head = rig.end_site_positions[rig.index("skullbase")]
        head_y, hips_y, feet_y = cam.project(np.array([
            top_of_head, rig.rest_positions[rig.index("sacroiliac")], [0.0, 0.0, 0.0]]), W, H)[:, 1]
        assert head_y < hips_y < feet_y
        assert abs(rows.min() - head_y) <= 3 and abs(rows.max() - feet_y) <= 6
        for y in (head_y + 5, hips_y):
            assert mask[int(y)].any()


@pytest.mark.display
def test_the_base_colour_texture_is_drawn(offscreen, tmp_path) -> None:
    rig = load_rig(edited(tmp_path, textured((40, 200, 90)), "textured.vrm"))
    img = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig)), front(rig))
    torso = cam_point(rig, front(rig), "vl5")
    assert mask_of(img, (40, 200, 90), 0.03)[torso[1] - 2:torso[1] + 3, torso[0] - 2:torso[0] + 3].all()


def cam_point(rig, cam: OrbitCamera, joint: str) -> tuple[int, int]:
    x, y = cam.project(rig.rest_positions[rig.index(joint)], W, H)[0]
    return int(round(x)), int(round(y))


@pytest.mark.display
def test_an_avatar_without_skin_data_gets_the_capsules_and_one_warning(
        offscreen, tmp_path, caplog) -> None:
    def unskinned(doc, _blob):
        for n in doc["nodes"]:
            n.pop("skin", None)
    rig = load_rig(edited(tmp_path, unskinned, "rigid.vrm"))
    with caplog.at_level(logging.WARNING, logger="live.view.avatar"):
        for _ in range(3):
            img = offscreen.render(ViewState(rig=rig, pose=raised_arm_pose(rig)), front(rig))
    warnings = [r for r in caplog.records if r.name == "live.view.avatar"]
    assert len(warnings) == 1 and "\n" not in warnings[0].getMessage()
    assert "no mesh has skin data" in warnings[0].getMessage()
    assert mask_of(img, THEME.right).sum() > 30          # the capsule figure's right arm


@pytest.mark.display
def test_render_frames_with_a_vrm_rig_show_the_avatar(tmp_path, magenta, capsys) -> None:
    import mido

    from live.cli import main
    song = tmp_path / "short.mid"
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.MetaMessage("set_tempo", tempo=500000))
    for k, note in enumerate([60, 64, 67, 72]):
        track.append(mido.Message("note_on", note=note, velocity=90, time=0 if k == 0 else 0))
        track.append(mido.Message("note_off", note=note, velocity=0, time=240))
    mid.save(song)
    frames = tmp_path / "frames"
    code = main(["render", str(song), "--rig", magenta.source, "-o", str(tmp_path / "s.bvh"),
                 "--fps", "10", "--frames", str(frames), "--video-size", "160x120"])
    assert code == 0, capsys.readouterr().err
    files = sorted(frames.glob("frame-*.png"))
    assert len(files) >= 5
    from PIL import Image
    for f in (files[0], files[-1]):
        img = np.asarray(Image.open(f).convert("RGB"))
        assert mask_of(img, MAGENTA).sum() > 150                 # the avatar
        assert not mask_of(img, THEME.right).any()               # not the capsules


@pytest.mark.display
def test_the_live_window_draws_the_avatar(magenta) -> None:
    from live.view import open_view, prepare
    prepare(headless=True)
    from live.view.offscreen import read_pixels
    state = ViewState(rig=magenta, pose=raised_arm_pose(magenta))
    view = open_view(lambda: state, headless=True, width=W, height=H, show_hud=False)
    try:
        view.on_draw()
        img = read_pixels(*view.window.get_framebuffer_size())
        assert mask_of(img, MAGENTA).sum() > 500 and not mask_of(img, THEME.right).any()
    finally:
        view.close()


def test_a_mesh_without_a_skin_rides_its_node(tmp_path, avatar) -> None:
    """A rigid mesh (a hat, glasses) on the head bone moves with the head."""
    rig0, _ = avatar

    def hat(doc, _blob):
        names = {n["name"]: i for i, n in enumerate(doc["nodes"])}
        doc["nodes"].append({"name": "hat", "mesh": 0, "translation": [0.0, 0.1, 0.0]})
        doc["nodes"][names["Head"]].setdefault("children", []).append(len(doc["nodes"]) - 1)
    path = edited(tmp_path, hat, "hat.vrm")
    rig, model = load_rig(path), load_skinned(path)
    assert len(model.primitives) == 2
    rigid = next(p for p in model.primitives if (p.weights[:, 0] == 1.0).all()
                 and len(set(p.slots[:, 0])) == 1)
    assert model.driver[rigid.slots[0, 0]] == rig.index("skullbase")
    rest = skin_vertices(rigid, joint_matrices(model, rig, rest_pose(rig)))
    head = rig.rest_positions[rig.index("skullbase")]
    # the node's rest: 10 cm above the head joint, turned into H-Anim axes
    assert np.allclose(rest[:3], head + (rigid.positions[:3] + [0.0, 0.1, 0.0]) * TO_HANIM,
                       atol=1e-5)
    pose = random_pose(rig0, 9)
    fk = forward_kinematics(rig, pose)
    j = rig.index("skullbase")
    want = fk.positions[j] + Rotation.from_quat(fk.rotations[j]).apply(rest - head) \
        + spread(rig, pose)[2]
    assert np.abs(skin_vertices(rigid, joint_matrices(model, rig, pose)) - want).max() < 1e-5


@pytest.mark.display
@pytest.mark.parametrize(("mode", "alpha"), [("MASK", 0.3), ("BLEND", 0.5), ("OPAQUE", 0.3)])
def test_alpha_modes(offscreen, tmp_path, mode: str, alpha: float) -> None:
    def change(doc, _blob):
        coloured(doc, _blob)
        for m in doc["materials"]:
            m["pbrMetallicRoughness"]["baseColorFactor"][3] = alpha
            m["alphaMode"], m["alphaCutoff"] = mode, 0.5
    rig = load_rig(edited(tmp_path, change, f"{mode}.vrm"))
    img = offscreen.render(ViewState(rig=rig, pose=rest_pose(rig)), front(rig))
    x, y = cam_point(rig, front(rig), "vl5")
    px = img[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3).astype(float).mean(axis=0)
    bg = np.asarray(THEME.background) * 255
    if mode == "MASK":          # under the cutoff: cut away, the background shows
        assert np.abs(px - bg).max() < 6 and not mask_of(img, MAGENTA).any()
    elif mode == "BLEND":       # half see-through: halfway from what is behind to the colour
        solid = offscreen.render(ViewState(rig=load_rig(edited(tmp_path, coloured, "solid.vrm")),
                                           pose=rest_pose(rig)), front(rig)).astype(float)
        behind = offscreen.render(ViewState(), front(rig)).astype(float)
        body = mask_of(solid.astype(np.uint8), MAGENTA)
        share = ((img - behind)[..., 0] / np.maximum((solid - behind)[..., 0], 1.0))[body]
        # one layer over most of the body; the mannequin's ball joints add layers
        assert 0.45 < np.median(share) < 0.55 and np.percentile(share, 5) > 0.4
    else:                       # OPAQUE ignores alpha
        assert mask_of(img, MAGENTA)[y, x]


@pytest.mark.display
def test_bench_view_times_the_avatar_and_the_capsules(tmp_path, capsys) -> None:
    import json

    from live.cli import main
    out = tmp_path / "bench.json"
    assert main(["bench", "view", "--rig", str(AVATAR), "--frames", "3", "--warmup", "1",
                 "--size", "160x120", "--out", str(out)]) == 0
    cases = json.loads(out.read_text())["cases"]
    assert [c["figure"] for c in cases] == ["avatar", "capsules"] * 3
    assert "[avatar]" in capsys.readouterr().out
