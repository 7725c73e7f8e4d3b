"""live.body.volume: a VRM avatar's body volume measured on its own mesh,
plausible for the test avatar (a slim wooden mannequin, 1.5 m), and the
motion planned with it keeps the arms out of the body."""
from __future__ import annotations

import numpy as np
import pytest

from live.body.contact import arm_penetration, body_capsules, segment_distance
from live.body.rig import forward_kinematics, rest_pose
from live.body.rigs import load_rig
from live.body.skin import joint_matrices, load_skinned, skin_vertices
from live.body.volume import mesh_volume
from tests.support.avatar_files import AVATAR, edited
from tests.support.motion_support import DEPTH_LIMIT


@pytest.fixture(scope="module")
def rig():
    return load_rig(AVATAR)


def test_the_avatars_radii_are_measured_and_plausible(rig) -> None:
    v = rig.volume
    assert rig.volume_radii == pytest.approx(mesh_volume(load_skinned(AVATAR), rig))
    assert set(rig.volume_radii) == {"torso_radius", "head_radius", "upper_arm_radius",
                                     "forearm_radius", "hand_radius"}
    assert v.hand_radius < v.forearm_radius < v.upper_arm_radius < v.torso_radius
    assert v.torso_radius > 2 * v.forearm_radius
    # the mannequin: a chest about 20 cm wide and 15 deep, limbs 4 to 8 cm thick, a 16 cm head
    assert 0.05 < v.torso_radius < 0.11 and 0.06 < v.head_radius < 0.11
    assert 0.02 < v.upper_arm_radius < 0.05 and 0.015 < v.forearm_radius < 0.04
    assert 0.01 < v.hand_radius < 0.035
    # not the proportional defaults (which give this avatar a 36 cm wide head)
    assert v.head_radius < 0.6 * load_rig(AVATAR).end_sites[rig.index("skullbase")][1]


def test_a_forearm_radius_is_the_typical_distance_of_its_surface(rig) -> None:
    model = load_skinned(AVATAR)
    rest = rest_pose(rig)
    prim = model.primitives[0]
    pts = skin_vertices(prim, joint_matrices(model, rig, rest))
    top = prim.slots[np.arange(len(prim.slots)), prim.weights.argmax(axis=1)]
    fore = np.isin(top, [k for k, b in enumerate(model.slot_bones) if b == "rightLowerArm"])
    fk = forward_kinematics(rig, rest)
    caps = body_capsules(rig, fk.positions, fk.rotations)
    a, b = caps.ends[caps.names.index("r_fore")]
    d = segment_distance(pts[fore], pts[fore], a, b)
    # about half the right forearm's own vertices are inside the capsule, half outside
    inside = (d <= rig.volume.forearm_radius).mean()
    assert 0.3 < inside < 0.7


def test_an_avatar_without_skin_keeps_the_proportional_volume(tmp_path) -> None:
    def unskinned(doc):
        for n in doc["nodes"]:
            n.pop("skin", None)
    bare = load_rig(edited(tmp_path, unskinned))
    assert bare.volume_radii is None
    assert bare.volume.torso_radius == pytest.approx(
        0.7 * 0.5 * abs(bare.shoulder("left")[0] - bare.shoulder("right")[0]))


@pytest.mark.parametrize("preset", [None, "large_l1"])
def test_the_demo_on_the_avatar_keeps_its_arms_out_of_its_body(preset) -> None:
    from tests.support.motion_support import planned
    p = planned("demo", str(AVATAR), preset)
    assert p.rig.volume_radii                       # planned with the measured volume
    times = np.arange(0.0, p.song.duration_s + 1.0, 1.0 / 30.0)
    pos, rot = p.fk(times)
    depth = arm_penetration(p.rig, pos, rot)
    assert depth.max() < DEPTH_LIMIT, f"{depth.max() * 100:.1f} cm at frame {depth.argmax()}"
