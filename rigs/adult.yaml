# Adult, about 1.75 m. H-Anim LOA1 (18 joints) and LOA2's fingers (30), rest pose a T-pose.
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
  # H-Anim LOA2's finger joints (no metacarpals): offsets in hand lengths (wrist to
  # middle fingertip, 0.17 m here) after a hand's proportions; palms down in the T-pose.
  - {name: l_thumb1, parent: l_wrist, offset: [0.0136, -0.0068, 0.017], unity: LeftThumbProximal}
  - {name: l_thumb2, parent: l_thumb1, offset: [0.032, -0.008, 0.024], unity: LeftThumbIntermediate}
  - {name: l_thumb3, parent: l_thumb2, offset: [0.0254, -0.0051, 0.0127], unity: LeftThumbDistal,
     end_site: [0.0225, -0.0045, 0.0112]}
  - {name: l_index1, parent: l_wrist, offset: [0.0833, 0.0, 0.0221], unity: LeftIndexProximal}
  - {name: l_index2, parent: l_index1, offset: [0.0391, 0.0, 0.0], unity: LeftIndexIntermediate}
  - {name: l_index3, parent: l_index2, offset: [0.0221, 0.0, 0.0], unity: LeftIndexDistal,
     end_site: [0.017, 0.0, 0.0]}
  - {name: l_middle1, parent: l_wrist, offset: [0.0884, 0.0, 0.0077], unity: LeftMiddleProximal}
  - {name: l_middle2, parent: l_middle1, offset: [0.0408, 0.0, 0.0], unity: LeftMiddleIntermediate}
  - {name: l_middle3, parent: l_middle2, offset: [0.0238, 0.0, 0.0], unity: LeftMiddleDistal,
     end_site: [0.017, 0.0, 0.0]}
  - {name: l_ring1, parent: l_wrist, offset: [0.085, -0.0009, -0.0077], unity: LeftRingProximal}
  - {name: l_ring2, parent: l_ring1, offset: [0.0374, 0.0, 0.0], unity: LeftRingIntermediate}
  - {name: l_ring3, parent: l_ring2, offset: [0.0221, 0.0, 0.0], unity: LeftRingDistal,
     end_site: [0.0153, 0.0, 0.0]}
  - {name: l_pinky1, parent: l_wrist, offset: [0.0765, -0.0026, -0.0213], unity: LeftLittleProximal}
  - {name: l_pinky2, parent: l_pinky1, offset: [0.0289, 0.0, 0.0], unity: LeftLittleIntermediate}
  - {name: l_pinky3, parent: l_pinky2, offset: [0.017, 0.0, 0.0], unity: LeftLittleDistal,
     end_site: [0.0136, 0.0, 0.0]}
  - {name: r_thumb1, parent: r_wrist, offset: [-0.0136, -0.0068, 0.017], unity: RightThumbProximal}
  - {name: r_thumb2, parent: r_thumb1, offset: [-0.032, -0.008, 0.024], unity: RightThumbIntermediate}
  - {name: r_thumb3, parent: r_thumb2, offset: [-0.0254, -0.0051, 0.0127], unity: RightThumbDistal,
     end_site: [-0.0225, -0.0045, 0.0112]}
  - {name: r_index1, parent: r_wrist, offset: [-0.0833, 0.0, 0.0221], unity: RightIndexProximal}
  - {name: r_index2, parent: r_index1, offset: [-0.0391, 0.0, 0.0], unity: RightIndexIntermediate}
  - {name: r_index3, parent: r_index2, offset: [-0.0221, 0.0, 0.0], unity: RightIndexDistal,
     end_site: [-0.017, 0.0, 0.0]}
  - {name: r_middle1, parent: r_wrist, offset: [-0.0884, 0.0, 0.0077], unity: RightMiddleProximal}
  - {name: r_middle2, parent: r_middle1, offset: [-0.0408, 0.0, 0.0], unity: RightMiddleIntermediate}
  - {name: r_middle3, parent: r_middle2, offset: [-0.0238, 0.0, 0.0], unity: RightMiddleDistal,
     end_site: [-0.017, 0.0, 0.0]}
  - {name: r_ring1, parent: r_wrist, offset: [-0.085, -0.0009, -0.0077], unity: RightRingProximal}
  - {name: r_ring2, parent: r_ring1, offset: [-0.0374, 0.0, 0.0], unity: RightRingIntermediate}
  - {name: r_ring3, parent: r_ring2, offset: [-0.0221, 0.0, 0.0], unity: RightRingDistal,
     end_site: [-0.0153, 0.0, 0.0]}
  - {name: r_pinky1, parent: r_wrist, offset: [-0.0765, -0.0026, -0.0213], unity: RightLittleProximal}
  - {name: r_pinky2, parent: r_pinky1, offset: [-0.0289, 0.0, 0.0], unity: RightLittleIntermediate}
  - {name: r_pinky3, parent: r_pinky2, offset: [-0.017, 0.0, 0.0], unity: RightLittleDistal,
     end_site: [-0.0136, 0.0, 0.0]}
