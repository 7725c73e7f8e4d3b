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


def vrm1_copy(tmp_path: Path, turn: bool = True, name: str = "avatar1.vrm") -> Path:
    """The test avatar as VRM 1.0: the humanoid under VRMC_vrm and, since a VRM
    1.0 avatar faces +Z where a 0.x one faces -Z, the scene turned half a turn
    about Y (on its root nodes: their children follow)."""
    doc, blob = read_glb(AVATAR)
    vrm0 = doc["extensions"].pop("VRM")
    doc["extensionsUsed"] = [e for e in doc["extensionsUsed"] if e != "VRM"] + ["VRMC_vrm"]
    doc["extensions"]["VRMC_vrm"] = {
        "specVersion": "1.0",
        "meta": {"name": vrm0["meta"]["title"], "authors": [vrm0["meta"]["author"]],
                 "licenseUrl": "https://vrm.dev/licenses/1.0/"},
        "humanoid": {"humanBones": {b["bone"]: {"node": b["node"]}
                                    for b in vrm0["humanoid"]["humanBones"]}},
    }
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
