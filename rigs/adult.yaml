# Adult, about 1.75 m. H-Anim LOA1, 18 joints, rest pose a T-pose.
# Offsets are from the parent joint, in metres, in the H-Anim frame:
# +Y up, +Z the character's front, +X the character's LEFT. Feet stand on y = 0
# (the toe tips touch it). Proportions after Drillis & Contini's segment table.
# `unity` names the Unity HumanBodyBones bone a VMC receiver drives (null: none).
# `end_site` (leaves only) is the tip drawn and written to BVH: toe, head top, hand.
name: adult
description: adult, 1.75 m
limits:
  elbow_flexion_deg: [0, 150]     # 0 = straight; the elbow never hyperextends
  wrist_bend_deg: 40             # the hand bends off the forearm's line at most this far
# Body volume (capsule radii, m): what the arms are kept out of (live/body/contact.py).
# Any radius left out is derived from the rig's own lengths.
body:
  torso_radius: 0.119      # pelvis to between the shoulders
  head_radius: 0.106       # skullbase to the head's centre
  upper_arm_radius: 0.045
  forearm_radius: 0.037
  hand_radius: 0.031
joints:
  - {name: HumanoidRoot, parent: null,         offset: [0.0, 0.95, 0.0],     unity: null}
  - {name: sacroiliac,   parent: HumanoidRoot, offset: [0.0, 0.02, -0.01],   unity: Hips}
  - {name: l_hip,        parent: sacroiliac,   offset: [0.09, -0.07, 0.01],  unity: LeftUpperLeg}
  - {name: l_knee,       parent: l_hip,        offset: [0.0, -0.41, 0.01],   unity: LeftLowerLeg}
  - {name: l_ankle,      parent: l_knee,       offset: [0.0, -0.415, -0.03], unity: LeftFoot}
  - {name: l_midtarsal,  parent: l_ankle,      offset: [0.0, -0.045, 0.09],  unity: LeftToes,
     end_site: [0.0, -0.03, 0.12]}
  - {name: r_hip,        parent: sacroiliac,   offset: [-0.09, -0.07, 0.01], unity: RightUpperLeg}
  - {name: r_knee,       parent: r_hip,        offset: [0.0, -0.41, 0.01],   unity: RightLowerLeg}
  - {name: r_ankle,      parent: r_knee,       offset: [0.0, -0.415, -0.03], unity: RightFoot}
  - {name: r_midtarsal,  parent: r_ankle,      offset: [0.0, -0.045, 0.09],  unity: RightToes,
     end_site: [0.0, -0.03, 0.12]}
  - {name: vl5,          parent: sacroiliac,   offset: [0.0, 0.10, -0.02],   unity: Spine}
  - {name: skullbase,    parent: vl5,          offset: [0.0, 0.54, 0.01],    unity: Head,
     end_site: [0.0, 0.14, 0.02]}
  - {name: l_shoulder,   parent: vl5,          offset: [0.17, 0.37, -0.01],  unity: LeftUpperArm}
  - {name: l_elbow,      parent: l_shoulder,   offset: [0.29, 0.0, 0.0],     unity: LeftLowerArm}
  - {name: l_wrist,      parent: l_elbow,      offset: [0.25, 0.0, 0.0],     unity: LeftHand,
     end_site: [0.17, 0.0, 0.0]}
  - {name: r_shoulder,   parent: vl5,          offset: [-0.17, 0.37, -0.01], unity: RightUpperArm}
  - {name: r_elbow,      parent: r_shoulder,   offset: [-0.29, 0.0, 0.0],    unity: RightLowerArm}
  - {name: r_wrist,      parent: r_elbow,      offset: [-0.25, 0.0, 0.0],    unity: RightHand,
     end_site: [-0.17, 0.0, 0.0]}
