"""The test avatar (tests/data/vrm) and a GLB reader and writer of the tests'
own (struct + json, no pygltflib), to make edited and VRM 1.0 copies of it;
and the bones one VMC frame sends."""
from __future__ import annotations

import copy
import json
import struct
from pathlib import Path

from scipy.spatial.transform import Rotation

from live.body.rig import Pose, rest_pose
from live.output.vmc import VmcEncoder
from tests.support.oscwire import decode

AVATAR = Path(__file__).resolve().parent.parent / "data" / "vrm" / "cryptovoxels.vrm"


def read_glb(path: Path) -> tuple[dict, bytes]:
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data)
    doc, blob, at = None, b"", 12
    while at < length:
        size, kind = struct.unpack_from("<I4s", data, at)
        chunk = data[at + 8:at + 8 + size]
        if kind == b"JSON":
            doc = json.loads(chunk)
        elif kind == b"BIN\x00":
            blob = chunk
        at += 8 + size
    assert doc is not None
    return doc, blob


def write_glb(path: Path, doc: dict, blob: bytes) -> Path:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\x00" * (-len(blob) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    chunks += struct.pack("<I4s", len(blob), b"BIN\x00") + blob
    path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)
    return path


# VRM 0.x preset -> VRM 1.0 preset expression (those the copies carry)
VRM1_PRESET = {"blink": "blink", "joy": "happy", "sorrow": "sad", "fun": "relaxed", "angry": "angry",
               "a": "aa", "i": "ih", "u": "ou", "e": "ee", "o": "oh"}


def vrm1_copy(tmp_path: Path, turn: bool = True, name: str = "avatar1.vrm",
              source: Path = AVATAR) -> Path:
    """The test avatar (or ``source``, a VRM 0.x file) as VRM 1.0: the humanoid
    and the preset expressions (binds by node) under VRMC_vrm and, since a VRM
    1.0 avatar faces +Z where a 0.x one faces -Z, the scene turned half a turn
    about Y (on its root nodes: their children follow)."""
    doc, blob = read_glb(source)
    vrm0 = doc["extensions"].pop("VRM")
    doc["extensionsUsed"] = [e for e in doc["extensionsUsed"] if e != "VRM"] + ["VRMC_vrm"]
    doc["extensions"]["VRMC_vrm"] = {
        "specVersion": "1.0",
        "meta": {"name": vrm0["meta"]["title"], "authors": [vrm0["meta"]["author"]],
                 "licenseUrl": "https://vrm.dev/licenses/1.0/"},
        "humanoid": {"humanBones": {b["bone"]: {"node": b["node"]}
                                    for b in vrm0["humanoid"]["humanBones"]}},
    }
    node_of = {n["mesh"]: i for i, n in enumerate(doc["nodes"]) if "mesh" in n}
    preset = {VRM1_PRESET[g["presetName"]]: {"morphTargetBinds": [
        {"node": node_of[b["mesh"]], "index": b["index"], "weight": b["weight"] / 100.0}
        for b in g["binds"]]}
        for g in vrm0["blendShapeMaster"]["blendShapeGroups"] if g["presetName"] in VRM1_PRESET}
    if preset:
        doc["extensions"]["VRMC_vrm"]["expressions"] = {"preset": preset}
    if turn:
        half = Rotation.from_euler("y", 180, degrees=True)
        for root in doc["scenes"][doc.get("scene", 0)]["nodes"]:
            n = doc["nodes"][root]
            n["translation"] = list(half.apply(n.get("translation", [0.0, 0.0, 0.0])))
            n["rotation"] = list((half * Rotation.from_quat(n.get("rotation", [0, 0, 0, 1]))).as_quat())
    return write_glb(tmp_path / name, doc, blob)



def edited(tmp_path: Path, change, name: str = "broken.vrm") -> Path:
    doc, blob = read_glb(AVATAR)
    doc = copy.deepcopy(doc)
    change(doc)
    return write_glb(tmp_path / name, doc, blob)


def sent_bones(rig, pose: Pose | None = None) -> dict[str, tuple]:
    """Bone/Pos and Root/Pos arguments of one encoded frame, by name."""
    pose = rest_pose(rig) if pose is None else pose
    messages = [m for d in VmcEncoder(rig).encode(pose, 0.0) for m in decode(d)]
    return {args[0]: args[1:] for address, _, args in messages
            if address in ("/VMC/Ext/Bone/Pos", "/VMC/Ext/Root/Pos")}


FACE_Y = (1.36, 1.46)      # the test avatar's face, glTF metres: its front half between these
BLINK_DELTA = (0.0, -0.03, 0.0)    # what the made-up Blink target does to it (down 3 cm) ...
JOY_DELTA = (0.0, 0.0, -0.02)      # ... and Joy (forward, VRM 0.x's front is -Z)
JOY_BIND = 50.0                     # Joy's bind weight (VRM 0.x: 0..100)


def with_face_morphs(tmp_path: Path, name: str = "face.vrm") -> Path:
    """The test avatar with two morph targets on its face and the blend shape
    groups binding them (Blink the first at 100, Joy the second at
    ``JOY_BIND``, Sorrow and Fun the second at 100): it has none of its own. Returns the file; ``face_morph_deltas`` gives the targets."""
    doc, blob = read_glb(AVATAR)
    prim = doc["meshes"][0]["primitives"][0]
    pos = _positions(doc, blob, prim)
    deltas = face_morph_deltas(pos)
    prim["targets"] = []
    for delta in deltas:
        offset = len(blob) + (-len(blob) % 4)
        blob += b"\x00" * (-len(blob) % 4) + delta.astype("<f4").tobytes()
        doc["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": len(delta) * 12})
        doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "type": "VEC3",
                                 "componentType": 5126, "count": len(delta),
                                 "min": delta.min(axis=0).tolist(), "max": delta.max(axis=0).tolist()})
        prim["targets"].append({"POSITION": len(doc["accessors"]) - 1})
    doc["buffers"][0]["byteLength"] = len(blob)
    doc["extensions"]["VRM"]["blendShapeMaster"]["blendShapeGroups"] = [
        {"name": "Blink", "presetName": "blink", "binds": [{"mesh": 0, "index": 0, "weight": 100}]},
        {"name": "Joy", "presetName": "joy", "binds": [{"mesh": 0, "index": 1, "weight": JOY_BIND}]},
        {"name": "Sorrow", "presetName": "sorrow", "binds": [{"mesh": 0, "index": 1, "weight": 100}]},
        {"name": "Fun", "presetName": "fun", "binds": [{"mesh": 0, "index": 1, "weight": 100}]},
        {"name": "A", "presetName": "a", "binds": []},
    ]
    return write_glb(tmp_path / name, doc, blob)


def _positions(doc: dict, blob: bytes, prim: dict):
    import numpy as np
    acc = doc["accessors"][prim["attributes"]["POSITION"]]
    view = doc["bufferViews"][acc["bufferView"]]
    at = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return np.frombuffer(blob, "<f4", acc["count"] * 3, at).reshape(-1, 3).astype(float)


def face_morph_deltas(positions):
    """The made-up targets (Blink, Joy) of ``with_face_morphs``: (2, v, 3)."""
    import numpy as np
    face = (positions[:, 1] > FACE_Y[0]) & (positions[:, 1] < FACE_Y[1]) & (positions[:, 2] < -0.02)
    out = np.zeros((2, *positions.shape))
    out[0, face], out[1, face] = BLINK_DELTA, JOY_DELTA
    return out


def avatar_positions():
    """The test avatar's mesh positions (glTF axes), as the file holds them."""
    doc, blob = read_glb(AVATAR)
    return _positions(doc, blob, doc["meshes"][0]["primitives"][0])
