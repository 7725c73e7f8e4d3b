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
    from live.body.skin import (
        Primitive,
        SkinError,
        SkinnedModel,
        joint_matrices,
        load_skinned,
        morphed_positions,
    )
    from live.body.spine import share_one

__all__ = ["arm_penetration", "AVATAR_SUFFIXES", "BodyTargets", "CURL_MAX", "decode_rgba",
           "DEFAULT_RIG", "elbow_turns", "FK", "forward_kinematics", "GltfDataError",
           "joint_matrices", "list_rigs", "LOA1_JOINTS", "load_rig", "load_skinned", "Material",
           "morphed_positions", "mul", "Pose", "Primitive", "quat_multiply_one",
           "quat_to_euler_zxy", "reach_radius", "rest_pose", "Rig", "rotate", "share_one", "sink",
           "SkinError", "SkinnedModel", "solve_pose", "solve_pose_rows"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
