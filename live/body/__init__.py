"""The body: H-Anim LOA1 rigs, forward kinematics and inverse kinematics."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.body.contact import arm_penetration
    from live.body.gltf import GltfDataError, decode_rgba
    from live.body.ik import BodyTargets, elbow_turns, reach_radius, solve_pose, solve_pose_rows
    from live.body.limbs import CURL_MAX, sink
    from live.body.materials import Material
    from live.body.rig import (
        AVATAR_SUFFIXES,
        DEFAULT_RIG,
        FK,
        LOA1_JOINTS,
        Pose,
        Rig,
        forward_kinematics,
        list_rigs,
        rest_pose,
    )
    from live.body.rigs import load_rig
    from live.body.rotations import mul, quat_multiply_one, quat_to_euler_zxy, rotate
    from live.body.skin import Primitive, SkinError, SkinnedModel, joint_matrices, load_skinned
    from live.body.spine import share_one

__all__ = ["AVATAR_SUFFIXES", "BodyTargets", "CURL_MAX", "DEFAULT_RIG", "FK", "GltfDataError",
           "LOA1_JOINTS", "Material", "Pose", "Primitive", "Rig", "SkinError", "SkinnedModel",
           "arm_penetration", "decode_rgba", "elbow_turns", "forward_kinematics", "joint_matrices",
           "list_rigs", "load_rig", "load_skinned", "mul", "quat_multiply_one",
           "quat_to_euler_zxy", "reach_radius", "rest_pose", "rotate", "share_one", "sink",
           "solve_pose", "solve_pose_rows"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
