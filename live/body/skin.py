"""A VRM avatar's meshes, skinned by the pose of its LOA1 planning rig.

``load_skinned(path)`` reads every mesh primitive of the avatar (positions,
normals, texture coordinates, vertex colours, JOINTS_0/WEIGHTS_0) with its
material, and turns its skins' joints into *slots*: one matrix each, per
frame, that takes a vertex from bind space to the posed body in H-Anim axes
(linear blend skinning: ``v' = sum_i w_i J[slot_i] v``). A mesh without a
skin hangs rigidly from its node and gets a slot of its own.

How the rig's pose reaches the avatar's bones. The rig's joints stand for
humanoid bones (``LOA1_VRM_BONES``); their forward kinematics gives each one
a world rotation ``W`` (relative to the T-pose) and position ``P``, so the
bone moves by the rigid ``D = (W, P - W P0)`` (``P0`` its rest position). A
node the rig has no joint for (Chest, Neck, Shoulders, fingers, hair) moves
with its nearest mapped ancestor, which keeps it where the rig's offsets put
it: the rig spans Spine -> Head with one offset, the avatar's Neck and
Shoulders lie on the way and turn with the Spine. Where Chest/UpperChest
carry the head and both arms, they and Spine share the Spine's bend as the
VMC stream sends it (live/body/spine.py): they get drivers of their own and
everything above them moves by the spread's small shift. Nodes above Hips
follow the root. So ``J[slot] = D[driver[slot]] @ bind[slot]``, with
``bind = C @ M0 @ IBM`` fixed at load (``C`` the VRM version's turn into
H-Anim axes, ``M0`` the joint's rest world matrix, ``IBM`` its inverse
bind matrix).

The face's expressions are morph targets laid on before the skinning. The
VRM's own expressions (VRM 0.x ``blendShapeMaster.blendShapeGroups``, binds
by mesh; VRM 1.0 ``expressions.preset``, binds by node) name the meshes'
POSITION targets and their weights; at load each primitive gets one delta
array per expression it takes part in (``Primitive.morphs``, keyed by VRM 0.x
preset name, lower case), so a frame only adds ``w * delta`` per expression
(``morphed_positions``).

Errors are one-line ``SkinError``s naming the file (the view then draws the
capsule figure instead).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from live.body.gltf import GltfDataError, binary_chunk, read_accessor
from live.body.materials import Material, material, used_images
from live.body.rig import (
    FINGER_JOINTS,
    LOA1_JOINTS,
    LOA2_HAND_JOINTS,
    Pose,
    Rig,
    forward_kinematics,
)
from live.body.spine import carried_joints, spine_points, spread
from live.body.vrm import (
    LOA1_VRM_BONES,
    TO_HANIM,
    finger_nodes,
    humanoid_bones,
    node_parents,
    read_glb,
    shared_spine_bones,
    world_matrices,
)
from live.errors import LiveMotionError, RigError

TRIANGLES = 4                      # primitive mode (glTF 2.0 §3.7.2.1); others are skipped


class SkinError(LiveMotionError, ValueError):
    """An avatar's meshes cannot be drawn skinned; one line naming the file."""


@dataclass(frozen=True, slots=True, eq=False)
class Primitive:
    """One triangle list in bind space; ``slots`` index SkinnedModel.bind."""

    positions: np.ndarray     # (v, 3) float32
    normals: np.ndarray       # (v, 3) float32, unit (zeros when the file gives none)
    uvs: np.ndarray           # (v, 2) float32
    colours: np.ndarray       # (v, 4) float32, white when the file gives none
    slots: np.ndarray         # (v, 4) int32
    weights: np.ndarray       # (v, 4) float32, rows summing to 1
    indices: np.ndarray       # (3t,) uint32
    material: int             # into SkinnedModel.materials
    name: str = ""
    # expression (VRM 0.x preset, lower case) -> (v, 3) float32 bind-space
    # position deltas at weight 1, its binds' targets summed (module doc)
    morphs: tuple[tuple[str, np.ndarray], ...] = ()


@dataclass(frozen=True, slots=True, eq=False)
class SkinnedModel:
    """A VRM's drawable meshes and how the rig's pose moves them (module doc).

    ``driver[k]`` is the rig joint (an index into the rig's joints) that
    moves slot ``k``, or ``len(rig) + i`` for the ``i``-th spine
    bone below the top of a spread spine (``spine_bones`` > 1: module doc)."""

    source: str
    version: str
    primitives: tuple[Primitive, ...]
    materials: tuple[Material, ...]
    images: tuple[bytes, ...]           # encoded (PNG, JPEG); b"" for those no material uses
    bind: np.ndarray                    # (k, 4, 4) C @ M0 @ IBM, H-Anim axes
    driver: np.ndarray                  # (k,) int
    slot_nodes: tuple[int, ...]         # the glTF node of each slot
    slot_bones: tuple[str | None, ...]  # the humanoid bone at or above it (None: none)
    spine_bones: int = 1                # Spine and the bones sharing its bend
    expressions: frozenset[str] = frozenset()   # those some primitive's morphs carry

    @property
    def vertex_count(self) -> int:
        return sum(len(p.positions) for p in self.primitives)

    @property
    def triangle_count(self) -> int:
        return sum(len(p.indices) // 3 for p in self.primitives)


# --- loading ------------------------------------------------------------------

def load_skinned(path: str | Path) -> SkinnedModel:
    """The avatar in ``path`` ready to draw; raises SkinError (one line).
    Kept per file and modification time: the view asks once per frame."""
    try:
        stamp = Path(path).stat().st_mtime_ns
    except OSError as err:
        raise SkinError(f"{path}: cannot read: {err.strerror or err}") from None
    return _load_cached(str(Path(path)), stamp)


@lru_cache(maxsize=8)
def _load_cached(path: str, stamp: int) -> SkinnedModel:
    where = Path(path)
    try:
        gltf = read_glb(where)
        version, bones = humanoid_bones(gltf, where)
        parent = node_parents(gltf, where)
    except RigError as err:
        raise SkinError(str(err)) from None
    try:
        return _model(gltf, binary_chunk(gltf), path, version, bones, parent)
    except GltfDataError as err:
        raise SkinError(f"{path}: {err}") from None


def _model(gltf: Any, blob: bytes, path: str, version: str, bones: dict[str, int],
           parent: list[int]) -> SkinnedModel:
    world = world_matrices(gltf, parent)
    if np.isnan(world).any():
        raise SkinError(f"{path}: the node hierarchy has a cycle")
    turn = np.diag([*TO_HANIM[version], 1.0])
    shares = shared_spine_bones(bones, parent)
    drivers = _node_drivers(bones, parent, shares, finger_nodes(bones, parent, version))
    slot_of: dict[tuple[int, int], int] = {}      # (skin or -1 - node, joint node) -> slot
    bind: list[np.ndarray] = []
    slot_nodes: list[int] = []

    def slot(key: tuple[int, int], node: int, inverse_bind: np.ndarray) -> int:
        if key not in slot_of:
            slot_of[key] = len(bind)
            bind.append(turn @ world[node] @ inverse_bind)
            slot_nodes.append(node)
        return slot_of[key]

    binds = expression_binds(gltf, version)
    primitives: list[Primitive] = []
    skinned = False
    for node_index in _scene_nodes(gltf, parent):
        node = gltf.nodes[node_index]
        if node.mesh is None:
            continue
        if not 0 <= node.mesh < len(gltf.meshes or ()):
            raise SkinError(f"{path}: node {node_index} names mesh {node.mesh}, which does not exist")
        mesh = gltf.meshes[node.mesh]
        skin_slots = None
        if node.skin is not None:
            skin_slots = _skin_slots(gltf, blob, path, node.skin, slot)
            skinned = True
        rigid = None if skin_slots is not None else slot((-1 - node_index, node_index),
                                                         node_index, np.eye(4))
        for k, prim in enumerate(mesh.primitives):
            if (prim.mode if prim.mode is not None else TRIANGLES) != TRIANGLES:
                continue       # points and lines: nothing a VRM body is made of
            name = f"mesh {mesh.name or node.mesh} primitive {k}"
            part = _primitive(gltf, blob, path, prim, name, skin_slots, rigid)
            primitives.append(_with_morphs(gltf, blob, path, part, prim, node.mesh, binds))
    if not skinned:
        raise SkinError(f"{path}: no mesh has skin data (a skin with JOINTS_0/WEIGHTS_0)")
    if not primitives:
        raise SkinError(f"{path}: no triangle mesh to draw")
    materials = tuple(material(gltf, i) for i in range(len(gltf.materials or ())))
    used = {p.material for p in primitives}
    if len(materials) in used:         # primitives without a material get glTF's default
        materials += (Material(),)
    images = tuple(used_images(gltf, blob, materials))
    return SkinnedModel(source=path, version=version, primitives=tuple(primitives),
                        materials=materials, images=images,
                        bind=np.asarray(bind, dtype=np.float64),
                        driver=np.asarray([drivers[n] for n in slot_nodes], dtype=np.intp),
                        slot_nodes=tuple(slot_nodes),
                        slot_bones=tuple(_humanoid_above(n, bones, parent) for n in slot_nodes),
                        spine_bones=1 + len(shares),
                        expressions=frozenset(n for p in primitives for n, _ in p.morphs))


def _scene_nodes(gltf: Any, parent: list[int]) -> list[int]:
    """Nodes of the default scene (all nodes when the file has no scene)."""
    scenes = gltf.scenes or ()
    if not scenes:
        return list(range(len(gltf.nodes)))
    roots = list(scenes[gltf.scene or 0].nodes or ()) if (gltf.scene or 0) < len(scenes) else []
    out, stack = [], roots[::-1]
    while stack:
        i = stack.pop()
        out.append(i)
        stack.extend((gltf.nodes[i].children or ())[::-1])
    return out


def _node_drivers(bones: dict[str, int], parent: list[int],
                  shares: tuple[str, ...], fingers: dict[str, int] | None = None) -> list[int]:
    """Each node's driver: its own rig joint (LOA1's, and LOA2's fingers when
    the rig has them: ``fingers``, vrm.finger_nodes), else its nearest driven
    ancestor's, else the root's (HumanoidRoot, 0). With a spread spine the
    bones below its top get the extra drivers (after the rig's joints) and
    the top one vl5's."""
    joints = LOA2_HAND_JOINTS if fingers else LOA1_JOINTS
    own = {bones[b]: LOA1_JOINTS.index(j) for j, b in LOA1_VRM_BONES.items() if b in bones}
    for j, node in (fingers or {}).items():
        if j in FINGER_JOINTS:
            own[node] = joints.index(j)
    if shares:
        chain = ["spine", *shares]
        for i, bone in enumerate(chain[:-1]):
            own[bones[bone]] = len(joints) + i
        own[bones[chain[-1]]] = LOA1_JOINTS.index("vl5")
    out = [-1] * len(parent)

    def driver(n: int) -> int:
        path = []
        while n >= 0 and out[n] < 0 and n not in own:
            path.append(n)
            n = parent[n]
        d = 0 if n < 0 else out[n] if out[n] >= 0 else own[n]
        if n >= 0:
            out[n] = d
        for m in path:
            out[m] = d
        return d

    for n in range(len(parent)):
        driver(n)
    return out


def _skin_slots(gltf: Any, blob: bytes, path: str, skin_index: int, slot: Any) -> np.ndarray:
    if not 0 <= skin_index < len(gltf.skins or ()):
        raise SkinError(f"{path}: a node names skin {skin_index}, which does not exist")
    skin = gltf.skins[skin_index]
    joints = list(skin.joints or ())
    if not joints or any(not 0 <= j < len(gltf.nodes) for j in joints):
        raise SkinError(f"{path}: skin {skin_index} has no joints or names a missing node")
    if skin.inverseBindMatrices is not None:
        raw = read_accessor(gltf, blob, skin.inverseBindMatrices)
        if raw.shape != (len(joints), 16):
            raise SkinError(f"{path}: skin {skin_index} has {len(raw)} inverse bind matrices "
                            f"for {len(joints)} joints")
        inverse = raw.reshape(-1, 4, 4).transpose(0, 2, 1)     # glTF stores columns first
    else:
        inverse = np.broadcast_to(np.eye(4), (len(joints), 4, 4))
    return np.asarray([slot((skin_index, j), j, inverse[k]) for k, j in enumerate(joints)],
                      dtype=np.int32)


def _primitive(gltf: Any, blob: bytes, path: str, prim: Any, name: str,
               skin_slots: np.ndarray | None, rigid: int | None) -> Primitive:
    attrs = prim.attributes
    if attrs.POSITION is None:
        raise SkinError(f"{path}: {name} has no POSITION")
    pos = read_accessor(gltf, blob, attrs.POSITION)
    n = len(pos)

    def optional(index: int | None, width: int, default: tuple[float, ...]) -> np.ndarray:
        if index is None:
            return np.tile(np.asarray(default, dtype=np.float32), (n, 1))
        data = read_accessor(gltf, blob, index).astype(np.float64)
        if len(data) != n:
            raise SkinError(f"{path}: {name}: an attribute has {len(data)} values for {n} vertices")
        if data.shape[1] < width:        # COLOR_0 as RGB: opaque
            data = np.c_[data, np.ones((n, width - data.shape[1]))]
        return data[:, :width].astype(np.float32)

    normals = optional(attrs.NORMAL, 3, (0.0, 0.0, 0.0))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 1e-9, normals / np.maximum(length, 1e-9), 0.0).astype(np.float32)
    if skin_slots is not None:
        if attrs.JOINTS_0 is None or attrs.WEIGHTS_0 is None:
            raise SkinError(f"{path}: {name} belongs to a skin but has no JOINTS_0/WEIGHTS_0")
        joints = read_accessor(gltf, blob, attrs.JOINTS_0)
        weights = read_accessor(gltf, blob, attrs.WEIGHTS_0).astype(np.float64)
        if joints.shape != (n, 4) or weights.shape != (n, 4):
            raise SkinError(f"{path}: {name}: JOINTS_0/WEIGHTS_0 are not one VEC4 per vertex")
        if joints.max(initial=0) >= len(skin_slots) or joints.min(initial=0) < 0:
            raise SkinError(f"{path}: {name}: JOINTS_0 names joint {int(joints.max())}, "
                            f"past the skin's {len(skin_slots)}")
        slots = skin_slots[joints.astype(np.intp)]
        weights = np.clip(weights, 0.0, None)
        total = weights.sum(axis=1, keepdims=True)
        # glTF wants rows summing to 1; exporters round, and an all-zero row
        # would collapse its vertex into the origin: it follows its first joint
        weights = np.where(total > 1e-8, weights / np.maximum(total, 1e-8), [1.0, 0.0, 0.0, 0.0])
    else:
        slots = np.full((n, 4), rigid, dtype=np.int32)
        weights = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    if prim.indices is not None:
        indices = read_accessor(gltf, blob, prim.indices)[:, 0].astype(np.uint32)
        if len(indices) and int(indices.max()) >= n:
            raise SkinError(f"{path}: {name}: an index is past its {n} vertices")
    else:
        indices = np.arange(n, dtype=np.uint32)
    indices = indices[:len(indices) - len(indices) % 3]
    material = prim.material if prim.material is not None \
        and 0 <= prim.material < len(gltf.materials or ()) else len(gltf.materials or ())
    return Primitive(positions=pos.astype(np.float32), normals=normals,
                     uvs=optional(attrs.TEXCOORD_0, 2, (0.0, 0.0)),
                     colours=optional(attrs.COLOR_0, 4, (1.0, 1.0, 1.0, 1.0)),
                     slots=slots.astype(np.int32), weights=weights.astype(np.float32),
                     indices=indices, material=int(material), name=name)


# VRM 1.0's preset expression -> VRM 0.x's preset name, as the protocol names them
VRM1_PRESETS = {"happy": "joy", "angry": "angry", "sad": "sorrow", "relaxed": "fun",
                "surprised": "surprised", "aa": "a", "ih": "i", "ou": "u", "ee": "e",
                "oh": "o", "blink": "blink", "blinkLeft": "blink_l", "blinkRight": "blink_r",
                "lookUp": "lookup", "lookDown": "lookdown", "lookLeft": "lookleft",
                "lookRight": "lookright", "neutral": "neutral"}


def expression_binds(gltf: Any, version: str) -> dict[str, tuple[tuple[int, int, float], ...]]:
    """The avatar's preset expressions: VRM 0.x preset name (lower case) ->
    ``(mesh, morph target, weight 0..1)`` binds. VRM 0.x weights are 0..100
    and bind a mesh; VRM 1.0's are 0..1 and bind a node (its mesh)."""
    ext = gltf.extensions or {}
    out: dict[str, tuple[tuple[int, int, float], ...]] = {}
    if version == "1.0":
        preset = ((ext.get("VRMC_vrm") or {}).get("expressions") or {}).get("preset") or {}
        for name, expr in preset.items():
            key = VRM1_PRESETS.get(name)
            rows = []
            for b in (expr or {}).get("morphTargetBinds") or ():
                node = b.get("node")
                if isinstance(node, int) and 0 <= node < len(gltf.nodes) \
                        and gltf.nodes[node].mesh is not None:
                    rows.append((int(gltf.nodes[node].mesh), int(b.get("index", -1)),
                                 float(b.get("weight", 1.0))))
            if key and rows:
                out[key] = tuple(rows)
        return out
    groups = ((ext.get("VRM") or {}).get("blendShapeMaster") or {}).get("blendShapeGroups") or ()
    for group in groups:
        key = str(group.get("presetName") or "").lower()
        rows = [(int(b.get("mesh", -1)), int(b.get("index", -1)), float(b.get("weight", 100.0)) / 100.0)
                for b in group.get("binds") or ()]
        if key and key != "unknown" and rows:
            out[key] = tuple(rows)
    return out


def _with_morphs(gltf: Any, blob: bytes, path: str, part: Primitive, prim: Any, mesh: int,
                 binds: dict[str, tuple[tuple[int, int, float], ...]]) -> Primitive:
    """``part`` with the position deltas of each expression binding its mesh."""
    targets = prim.targets or ()
    morphs = []
    for name, rows in binds.items():
        delta = np.zeros_like(part.positions, dtype=np.float64)
        used = False
        for m, index, weight in rows:
            if m != mesh or weight == 0.0:
                continue
            if not 0 <= index < len(targets):
                raise SkinError(f"{path}: expression {name!r} binds morph target {index} of "
                                f"mesh {mesh}, which has {len(targets)}")
            accessor = targets[index].get("POSITION") if isinstance(targets[index], dict) \
                else getattr(targets[index], "POSITION", None)
            if accessor is None:
                continue
            d = read_accessor(gltf, blob, accessor)
            if d.shape != delta.shape:
                raise SkinError(f"{path}: {part.name}: morph target {index} has {len(d)} "
                                f"deltas for {len(delta)} vertices")
            delta += weight * d
            used = True
        if used:
            morphs.append((name, delta.astype(np.float32)))
    if not morphs:
        return part
    return replace(part, morphs=tuple(sorted(morphs)))


def morphed_positions(primitive: Primitive, weights: Mapping[str, float]) -> np.ndarray:
    """(v, 3) float32 bind-space positions with the expressions' deltas laid
    on: ``positions + sum_e weights[e] * delta_e`` (names the primitive does
    not take, and weights of 0, add nothing)."""
    out = primitive.positions
    for name, delta in primitive.morphs:
        w = weights.get(name, 0.0)
        if w:
            out = out + np.float32(w) * delta
    return out


def _humanoid_above(node: int, bones: dict[str, int], parent: list[int]) -> str | None:
    by_node = {n: b for b, n in bones.items()}
    while node >= 0 and node not in by_node:
        node = parent[node]
    return by_node.get(node)


# --- the per-frame maths ------------------------------------------------------

def rigid(quats: np.ndarray, positions: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(n, 4, 4) ``[W | P - W P0]``: the rigid motions taking points at rest
    positions ``rest`` to ``positions`` turned by ``quats`` (n, 4)."""
    rot = Rotation.from_quat(quats).as_matrix()
    out = np.zeros((len(rot), 4, 4))
    out[:, :3, :3] = rot
    out[:, :3, 3] = positions - np.einsum("nij,nj->ni", rot, rest)
    out[:, 3, 3] = 1.0
    return out


def joint_deltas(rig: Rig, pose: Pose, spine_bones: int = 1) -> np.ndarray:
    """The rigid motion (4, 4) from the T-pose to ``pose`` of every rig joint
    (H-Anim axes, module doc), then of the spine bones below the top of a
    spread spine (``spine_bones`` > 1, live/body/spine.py), whose top and
    everything above it are moved by the spread's shift."""
    fk = forward_kinematics(rig, pose)
    out = rigid(fk.rotations, fk.positions, rig.rest_positions)
    if spine_bones <= 1:
        return out
    points = spine_points(rig)
    if len(points) != spine_bones:
        raise ValueError(f"rig {rig.name} spreads its spine over {len(points)} bones, "
                         f"its meshes over {spine_bones}: load both from the same file")
    rots, pos, shift = spread(rig, pose, fk)
    out[[rig.index("vl5"), *carried_joints(rig)], :3, 3] += shift
    return np.concatenate([out, rigid(rots[:-1], pos[:-1], points[:-1])])


def joint_matrices(model: SkinnedModel, rig: Rig, pose: Pose) -> np.ndarray:
    """(k, 4, 4) float32 skinning matrices of ``pose``: bind space -> the posed
    body, H-Anim axes. ``rig`` is the planning rig loaded from the same file."""
    deltas = joint_deltas(rig, pose, model.spine_bones)
    return np.matmul(deltas[model.driver], model.bind).astype(np.float32)


def skin_vertices(primitive: Primitive, matrices: np.ndarray,
                  positions: np.ndarray | None = None) -> np.ndarray:
    """Linear blend skinning on the CPU: (v, 3) posed positions (the reference
    for the vertex shader, and the body volume's input); ``positions``: the
    bind-space ones to skin (``morphed_positions``), the primitive's own if None."""
    mats = np.asarray(matrices, dtype=np.float64)[primitive.slots]        # (v, 4, 4, 4)
    blended = np.einsum("vk,vkij->vij", primitive.weights.astype(np.float64), mats)
    p = (primitive.positions if positions is None else positions).astype(np.float64)
    return np.einsum("vij,vj->vi", blended[:, :3, :3], p) + blended[:, :3, 3]
