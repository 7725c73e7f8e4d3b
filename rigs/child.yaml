# Child, about 1.2 m (six or seven years old): a larger head and shorter legs
# than a scaled adult. H-Anim LOA1, 18 joints, rest pose a T-pose.
# Offsets are from the parent joint, in metres, in the H-Anim frame:
# +Y up, +Z the character's front, +X the character's LEFT. Feet stand on y = 0
# (the toe tips touch it).
# `unity` names the Unity HumanBodyBones bone a VMC receiver drives (null: none).
# `end_site` (leaves only) is the tip drawn and written to BVH: toe, head top, hand.
name: child
description: child, 1.2 m
limits:
  elbow_flexion_deg: [0, 145]     # 0 = straight; the elbow never hyperextends
  wrist_bend_deg: 40             # the hand bends off the forearm's line at most this far
# Body volume (capsule radii, m): what the arms are kept out of (live/body/contact.py).
# Any radius left out is derived from the rig's own lengths.
body:
  torso_radius: 0.084      # pelvis to between the shoulders
  head_radius: 0.106       # skullbase to the head's centre
  upper_arm_radius: 0.031
  forearm_radius: 0.026
  hand_radius: 0.022
joints:
  - {name: HumanoidRoot, parent: null,         offset: [0.0, 0.62, 0.0],      unity: null}
  - {name: sacroiliac,   parent: HumanoidRoot, offset: [0.0, 0.015, -0.005],  unity: Hips}
  - {name: l_hip,        parent: sacroiliac,   offset: [0.065, -0.055, 0.005], unity: LeftUpperLeg}
  - {name: l_knee,       parent: l_hip,        offset: [0.0, -0.26, 0.005],   unity: LeftLowerLeg}
  - {name: l_ankle,      parent: l_knee,       offset: [0.0, -0.27, -0.015],  unity: LeftFoot}
  - {name: l_midtarsal,  parent: l_ankle,      offset: [0.0, -0.03, 0.06],    unity: LeftToes,
     end_site: [0.0, -0.02, 0.08]}
  - {name: r_hip,        parent: sacroiliac,   offset: [-0.065, -0.055, 0.005], unity: RightUpperLeg}
  - {name: r_knee,       parent: r_hip,        offset: [0.0, -0.26, 0.005],   unity: RightLowerLeg}
  - {name: r_ankle,      parent: r_knee,       offset: [0.0, -0.27, -0.015],  unity: RightFoot}
  - {name: r_midtarsal,  parent: r_ankle,      offset: [0.0, -0.03, 0.06],    unity: RightToes,
     end_site: [0.0, -0.02, 0.08]}
  - {name: vl5,          parent: sacroiliac,   offset: [0.0, 0.075, -0.015],  unity: Spine}
  - {name: skullbase,    parent: vl5,          offset: [0.0, 0.35, 0.005],    unity: Head,
     end_site: [0.0, 0.14, 0.015]}
  - {name: l_shoulder,   parent: vl5,          offset: [0.12, 0.24, -0.01],   unity: LeftUpperArm}
  - {name: l_elbow,      parent: l_shoulder,   offset: [0.20, 0.0, 0.0],      unity: LeftLowerArm}
  - {name: l_wrist,      parent: l_elbow,      offset: [0.17, 0.0, 0.0],      unity: LeftHand,
     end_site: [0.12, 0.0, 0.0]}
  - {name: r_shoulder,   parent: vl5,          offset: [-0.12, 0.24, -0.01],  unity: RightUpperArm}
  - {name: r_elbow,      parent: r_shoulder,   offset: [-0.20, 0.0, 0.0],     unity: RightLowerArm}
  - {name: r_wrist,      parent: r_elbow,      offset: [-0.17, 0.0, 0.0],     unity: RightHand,
     end_site: [-0.12, 0.0, 0.0]}
