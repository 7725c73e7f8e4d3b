"""The face in the window and the video: a VRM's expressions as morph-target
deltas laid on before the skinning (the glTF's deltas times the weight, on the
CPU and in the GPU's buffer), and the drawn eyes of a head without a face of
its own closing with a blink, on every built-in rig and the bundled avatar;
then ``render --frames``, whose frame at a blink's peak shows it."""
from __future__ import annotations

import ctypes
from pathlib import Path
from types import SimpleNamespace

import mido
import numpy as np
import pytest

from live.body.rig import forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.body.skin import (
    expression_binds,
    joint_matrices,
    load_skinned,
    morphed_positions,
    skin_vertices,
)
from live.motion.face import Face
from live.view import OrbitCamera, ViewState
from live.view.theme import Theme
from tests.support.avatar_files import (
    JOY_BIND,
    avatar_positions,
    face_morph_deltas,
    vrm1_copy,
    with_face_morphs,
)

BUNDLED = Path(__file__).resolve().parent.parent / "live" / "data" / "avatar.vrm"
W, H = 320, 320
THEME = Theme()
TO_HANIM = np.array([-1.0, 1.0, -1.0])          # VRM 0.x faces -Z: half a turn about Y


@pytest.fixture(scope="module")
def face_vrm(tmp_path_factory):
    return with_face_morphs(tmp_path_factory.mktemp("face"))


# --- the maths, on the CPU ----------------------------------------------------

def test_the_expressions_morph_deltas_are_the_gltfs_times_the_weight(face_vrm) -> None:
    model = load_skinned(face_vrm)
    assert model.expressions == {"blink", "joy", "sorrow", "fun"}   # "A" binds nothing: no morph
    prim = model.primitives[0]
    blink, joy = face_morph_deltas(avatar_positions())
    assert np.count_nonzero(blink.any(axis=1)) > 10
    morphs = dict(prim.morphs)
    assert np.array_equal(morphs["blink"], blink.astype(np.float32))
    assert np.allclose(morphs["joy"], JOY_BIND / 100.0 * joy, atol=1e-7)
    for w_blink, w_joy in ((0.0, 0.0), (1.0, 0.0), (0.37, 0.8)):
        got = morphed_positions(prim, {"blink": w_blink, "joy": w_joy, "angry": 1.0})
        want = avatar_positions() + w_blink * blink + w_joy * JOY_BIND / 100.0 * joy
        assert np.allclose(got, want, atol=1e-6)
    # skinned at rest, the morph moves the face by its deltas in H-Anim axes
    # (the face's vertices ride the head alone, at its rest, so rigidly)
    rig = load_rig(face_vrm)
    mats = joint_matrices(model, rig, rest_pose(rig))
    moved = skin_vertices(prim, mats, morphed_positions(prim, {"blink": 1.0})) \
        - skin_vertices(prim, mats)
    assert np.allclose(moved, blink * TO_HANIM, atol=1e-4)
    # an avatar with no expressions morphs nothing
    bundled = load_skinned(BUNDLED)
    assert bundled.expressions == frozenset()
    assert morphed_positions(bundled.primitives[0], {"blink": 1.0}) is bundled.primitives[0].positions


def test_vrm1_expressions_bind_by_node_and_take_vrm0_names() -> None:
    nodes = [SimpleNamespace(mesh=None), SimpleNamespace(mesh=3)]
    gltf = SimpleNamespace(nodes=nodes, extensions={"VRMC_vrm": {"expressions": {"preset": {
        "blink": {"morphTargetBinds": [{"node": 1, "index": 2, "weight": 1.0}]},
        "happy": {"morphTargetBinds": [{"node": 1, "index": 0, "weight": 0.5}]},
        "sad": {"morphTargetBinds": [{"node": 0, "index": 0, "weight": 1.0}]},   # no mesh
    }}}})
    assert expression_binds(gltf, "1.0") == {"blink": ((3, 2, 1.0),), "joy": ((3, 0, 0.5),)}
    vrm0 = SimpleNamespace(nodes=nodes, extensions={"VRM": {"blendShapeMaster": {"blendShapeGroups": [
        {"presetName": "Blink_L", "binds": [{"mesh": 0, "index": 4, "weight": 80}]},
        {"presetName": "unknown", "binds": [{"mesh": 0, "index": 1, "weight": 100}]}]}}})
    assert expression_binds(vrm0, "0.x") == {"blink_l": ((0, 4, 0.8),)}


# --- drawn ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def offscreen():
    from live.view.offscreen import Offscreen
    with Offscreen(W, H, samples=0, hud=False) as off:
        yield off


def face_camera(rig) -> OrbitCamera:
    head = forward_kinematics(rig, rest_pose(rig)).positions[rig.index("skullbase")]
    cam = OrbitCamera.framing(rig, upper_body=True)
    cam.target, cam.distance, cam.yaw, cam.pitch = head + np.array([0.0, 0.1, 0.0]), 0.7, 0.0, 0.0
    return cam


def dark(img: np.ndarray) -> np.ndarray:
    """The drawn eyes' pixels: dark as no body colour is, and warm where the
    dark background is blue."""
    c = img.astype(int)
    return (c.max(axis=-1) < 255 * max(THEME.eyes) + 10) & (c[..., 0] > c[..., 2] + 6)


@pytest.mark.display
@pytest.mark.parametrize("name", ["adult", "child", "tall", "bundled"])
def test_a_blink_closes_the_drawn_eyes(offscreen, name) -> None:
    rig = load_rig(BUNDLED if name == "bundled" else name)
    cam = face_camera(rig)
    pose = rest_pose(rig)
    shots = {b: offscreen.render(ViewState(rig=rig, pose=pose, face=Face(blink=b)), cam)
             for b in (0.0, 0.5, 1.0)}
    eyes = offscreen.scene.avatar(rig).eyes(rig) if name == "bundled" \
        else offscreen.scene.capsule_eyes(rig)
    centres = cam.project(eyes.centres, W, H)
    assert centres[0, 0] > centres[1, 0]          # the left eye on the image's right, from the front
    open_, half, shut = (dark(shots[b]) for b in (0.0, 0.5, 1.0))
    box = np.zeros_like(open_)
    x0, y0 = np.floor(centres.min(axis=0) - 20).astype(int)
    x1, y1 = np.ceil(centres.max(axis=0) + 20).astype(int)
    box[y0:y1, x0:x1] = True
    assert open_[box].sum() > 40                   # two dark eyes where they project ...
    assert not open_[~box].any()                   # ... and nowhere else
    assert shut[box].sum() < 0.35 * open_[box].sum() and shut[box].sum() > 0   # a line
    assert shut[box].sum() < half[box].sum() < open_[box].sum()
    for a, b in ((0.0, 1.0), (0.0, 0.5)):          # the rest of the frame is the same
        same = np.all(shots[a] == shots[b], axis=-1)
        assert same[~box].all() and not same[box].all()


@pytest.mark.display
def test_a_vrm_blinks_with_its_own_morph_targets(offscreen, face_vrm) -> None:
    from pyglet import gl
    rig = load_rig(face_vrm)
    cam = face_camera(rig)
    pose = rest_pose(rig)
    opened = offscreen.render(ViewState(rig=rig, pose=pose, face=Face()), cam)
    drawer = offscreen.scene.avatar(rig)
    assert drawer.eyes(rig) is None                  # it blinks itself: no drawn eyes
    assert not dark(opened).any()
    shut = offscreen.render(ViewState(rig=rig, pose=pose, face=Face(blink=1.0, joy=0.4)), cam)
    part = drawer.morphing[0]
    back = np.empty_like(part.prim.positions)       # what the GPU skins, read back
    gl.glBindBuffer(gl.GL_ARRAY_BUFFER, part.buffers[0].id)
    gl.glGetBufferSubData(gl.GL_ARRAY_BUFFER, 0, back.nbytes,
                          back.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
    assert np.array_equal(back, morphed_positions(part.prim, {"blink": 1.0, "joy": 0.4}))
    # the frames differ where the triangles touching the face's vertices are
    # drawn (morphed or not), and only there
    blink, _ = face_morph_deltas(avatar_positions())
    prim = load_skinned(face_vrm).primitives[0]
    tris = prim.indices.reshape(-1, 3)
    touched = tris[blink.any(axis=1)[tris].any(axis=1)].ravel()
    mats = joint_matrices(drawer.model, rig, pose)
    xy = np.concatenate([cam.project(skin_vertices(prim, mats, p)[touched], W, H)
                         for p in (prim.positions, back)])
    changed = np.any(opened != shut, axis=-1)
    ys, xs = np.nonzero(changed)
    assert changed.sum() > 100
    assert xs.min() >= xy[:, 0].min() - 2 and xs.max() <= xy[:, 0].max() + 2
    assert ys.min() >= xy[:, 1].min() - 2 and ys.max() <= xy[:, 1].max() + 2
    again = offscreen.render(ViewState(rig=rig, pose=pose, face=Face()), cam)
    assert np.array_equal(again, opened)             # open again: the file's own face


@pytest.mark.display
def test_render_frames_show_the_blink_at_its_peak(tmp_path, capsys) -> None:
    from PIL import Image

    from live.cli import main
    from live.config.loader import load_config
    from live.midi.song import load_song
    from live.motion.face import FIELDS
    from live.motion.params import MotionParams
    from live.render.piece import piece_faces, render_piece
    from live.segmentation.objective import SegmentParams
    song = tmp_path / "phrase.mid"        # a 3 s phrase: a blink just after it ends
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.MetaMessage("set_tempo", tempo=500000))
    for note in [60, 62, 64, 65, 67, 69, 71, 72, 71, 69, 67, 65]:
        track.append(mido.Message("note_on", note=note, velocity=80, time=0))
        track.append(mido.Message("note_off", note=note, velocity=0, time=240))
    mid.save(song)
    fps = 30.0
    config = load_config()
    loaded = load_song(str(song), config=config)
    piece = render_piece(loaded, load_rig("adult"), MotionParams.from_config(config),
                         SegmentParams.from_config(config), fps)
    blink = piece_faces(piece)[:, FIELDS.index("blink")]
    peak, rest = int(np.argmax(blink)), int(np.argmin(blink))
    assert blink[peak] > 0.5 and blink[rest] == 0.0
    frames = tmp_path / "frames"
    code = main(["render", str(song), "-o", str(tmp_path / "s.bvh"), "--fps", f"{fps:g}",
                 "--frames", str(frames), "--video-size", "480x480"])
    assert code == 0, capsys.readouterr().err
    files = sorted(frames.glob("frame-*.png"))
    assert len(files) == len(blink)
    shut, opened = (np.asarray(Image.open(files[i]).convert("RGB")) for i in (peak, rest))
    assert dark(opened).sum() > 1.5 * dark(shut).sum() > 0


def test_a_vrm1_copy_morphs_as_its_vrm0_file(face_vrm, tmp_path) -> None:
    v0 = load_skinned(face_vrm)
    v1 = load_skinned(vrm1_copy(tmp_path, source=face_vrm))
    assert v1.version == "1.0" and v1.expressions == v0.expressions
    for (n0, d0), (n1, d1) in zip(v0.primitives[0].morphs, v1.primitives[0].morphs, strict=True):
        assert n0 == n1 and np.allclose(d0, d1, atol=1e-7)
