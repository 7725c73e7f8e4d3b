# Tall adult, about 1.95 m. H-Anim LOA1, 18 joints, rest pose a T-pose.
# Offsets are from the parent joint, in metres, in the H-Anim frame:
# +Y up, +Z the character's front, +X the character's LEFT. Feet stand on y = 0
# (the toe tips touch it). Proportions after Drillis & Contini's segment table.
# `unity` names the Unity HumanBodyBones bone a VMC receiver drives (null: none).
# `end_site` (leaves only) is the tip drawn and written to BVH: toe, head top, hand.
name: tall
description: tall adult, 1.95 m
limits:
  elbow_flexion_deg: [0, 150]     # 0 = straight; the elbow never hyperextends
  wrist_bend_deg: 40             # the hand bends off the forearm's line at most this far
# Body volume (capsule radii, m): what the arms are kept out of (live/body/contact.py).
# Any radius left out is derived from the rig's own lengths.
body:
  torso_radius: 0.133      # pelvis to between the shoulders
  head_radius: 0.113       # skullbase to the head's centre
  upper_arm_radius: 0.050
  forearm_radius: 0.042
  hand_radius: 0.034
joints:
  - {name: HumanoidRoot, parent: null,         offset: [0.0, 1.07, 0.0],      unity: null}
  - {name: sacroiliac,   parent: HumanoidRoot, offset: [0.0, 0.02, -0.01],    unity: Hips}
  - {name: l_hip,        parent: sacroiliac,   offset: [0.10, -0.08, 0.01],   unity: LeftUpperLeg}
  - {name: l_knee,       parent: l_hip,        offset: [0.0, -0.46, 0.01],    unity: LeftLowerLeg}
  - {name: l_ankle,      parent: l_knee,       offset: [0.0, -0.465, -0.03],  unity: LeftFoot}
  - {name: l_midtarsal,  parent: l_ankle,      offset: [0.0, -0.05, 0.10],    unity: LeftToes,
     end_site: [0.0, -0.035, 0.13]}
  - {name: r_hip,        parent: sacroiliac,   offset: [-0.10, -0.08, 0.01],  unity: RightUpperLeg}
  - {name: r_knee,       parent: r_hip,        offset: [0.0, -0.46, 0.01],    unity: RightLowerLeg}
  - {name: r_ankle,      parent: r_knee,       offset: [0.0, -0.465, -0.03],  unity: RightFoot}
  - {name: r_midtarsal,  parent: r_ankle,      offset: [0.0, -0.05, 0.10],    unity: RightToes,
     end_site: [0.0, -0.035, 0.13]}
  - {name: vl5,          parent: sacroiliac,   offset: [0.0, 0.11, -0.02],    unity: Spine}
  - {name: skullbase,    parent: vl5,          offset: [0.0, 0.60, 0.01],     unity: Head,
     end_site: [0.0, 0.15, 0.02]}
  - {name: l_shoulder,   parent: vl5,          offset: [0.19, 0.41, -0.01],   unity: LeftUpperArm}
  - {name: l_elbow,      parent: l_shoulder,   offset: [0.325, 0.0, 0.0],     unity: LeftLowerArm}
  - {name: l_wrist,      parent: l_elbow,      offset: [0.28, 0.0, 0.0],      unity: LeftHand,
     end_site: [0.19, 0.0, 0.0]}
  - {name: r_shoulder,   parent: vl5,          offset: [-0.19, 0.41, -0.01],  unity: RightUpperArm}
  - {name: r_elbow,      parent: r_shoulder,   offset: [-0.325, 0.0, 0.0],    unity: RightLowerArm}
  - {name: r_wrist,      parent: r_elbow,      offset: [-0.28, 0.0, 0.0],     unity: RightHand,
     end_site: [-0.19, 0.0, 0.0]}
