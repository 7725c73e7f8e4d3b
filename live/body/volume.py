"""The body volume of a VRM avatar measured on its own skinned mesh.

For each capsule of the body volume (live/body/contact.py: torso, head, upper
arm, forearm, hand) the radius is the median distance, from the capsule's
segment in the rest pose, of the mesh vertices bound mostly to that part's
bone: a vertex belongs to the humanoid bone at or above the joint with its
largest weight (fingers count as the hand, hair as the head, the neck and
shoulders as nothing). The median follows the surface, so a wide and
shallow chest gets a radius between its half depth and half width; both
arms are pooled, the capsules being the same on both sides. The torso spans
several bones (hips, spine, chest, upper chest): its radius is the largest
of their medians, since a mesh's vertices crowd where it bends (a thin,
finely cut waist would otherwise outvote the chest the arms pass in front of).
"""
from __future__ import annotations

import numpy as np

from live.body.contact import body_capsules, segment_distance
from live.body.rig import Rig, forward_kinematics, rest_pose
from live.body.skin import SkinnedModel, joint_matrices, skin_vertices

# volume radius -> (capsule names in contact.body_capsules, humanoid bones of each side)
PARTS: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "torso_radius": (("torso", ("hips",)), ("torso", ("spine",)), ("torso", ("chest",)),
                     ("torso", ("upperChest",))),
    "head_radius": (("head", ("head", "jaw", "leftEye", "rightEye")),),
    "upper_arm_radius": (("r_upper", ("rightUpperArm",)), ("l_upper", ("leftUpperArm",))),
    "forearm_radius": (("r_fore", ("rightLowerArm",)), ("l_fore", ("leftLowerArm",))),
    "hand_radius": (("r_hand", ("rightHand",)), ("l_hand", ("leftHand",))),
}
MIN_VERTICES = 12          # fewer than this on a part: keep the proportional default
RADIUS_RANGE = (0.005, 0.5)   # metres, as a rig file's body: values


def _side_bones(bone: str) -> str | None:
    """Fingers belong to their hand."""
    for side in ("left", "right"):
        if bone.startswith(side) and any(f in bone for f in ("Thumb", "Index", "Middle",
                                                              "Ring", "Little")):
            return f"{side}Hand"
    return bone


def mesh_volume(model: SkinnedModel, rig: Rig) -> dict[str, float]:
    """Radii (``Rig.volume_radii`` keys) measured on the mesh; a part with too
    few vertices of its own is left out (the rig then derives it)."""
    rest = rest_pose(rig)
    fk = forward_kinematics(rig, rest)
    caps = body_capsules(rig, fk.positions, fk.rotations)
    ends = dict(zip(caps.names, caps.ends, strict=True))
    matrices = joint_matrices(model, rig, rest)
    bone_of_slot = [None if b is None else _side_bones(b) for b in model.slot_bones]
    verts: list[np.ndarray] = []
    bones: list[str | None] = []
    for prim in model.primitives:
        verts.append(skin_vertices(prim, matrices))
        top = prim.slots[np.arange(len(prim.slots)), np.argmax(prim.weights, axis=1)]
        bones.extend(bone_of_slot[s] for s in top)
    points = np.concatenate(verts)
    labels = np.asarray([b or "" for b in bones])
    out: dict[str, float] = {}
    for key, groups in PARTS.items():
        dist: dict[str, list[np.ndarray]] = {}
        for capsule, names in groups:
            mine = points[np.isin(labels, names)]
            if len(mine):
                a, b = ends[capsule]
                dist.setdefault(capsule, []).append(segment_distance(mine, mine, a, b))
        radius: float | None
        if key == "torso_radius":      # one capsule, several bones: the widest bone's median
            medians = [float(np.median(d)) for d in dist.get("torso", []) if len(d) >= MIN_VERTICES]
            radius = max(medians) if medians else None
        else:                          # both sides pooled
            pooled = np.concatenate([d for ds in dist.values() for d in ds]) if dist \
                else np.zeros(0)
            radius = float(np.median(pooled)) if len(pooled) >= MIN_VERTICES else None
        if radius is not None:
            out[key] = float(np.clip(radius, *RADIUS_RANGE))
    return out
