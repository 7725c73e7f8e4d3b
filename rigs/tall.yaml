# Tall adult, about 1.95 m. H-Anim LOA1 (18 joints) and LOA2's fingers (30), rest pose a T-pose.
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
  # H-Anim LOA2's finger joints (no metacarpals): offsets in hand lengths (wrist to
  # middle fingertip, 0.19 m here) after a hand's proportions; palms down in the T-pose.
  - {name: l_thumb1, parent: l_wrist, offset: [0.0152, -0.0076, 0.019], unity: LeftThumbProximal}
  - {name: l_thumb2, parent: l_thumb1, offset: [0.0358, -0.0089, 0.0268], unity: LeftThumbIntermediate}
  - {name: l_thumb3, parent: l_thumb2, offset: [0.0284, -0.0057, 0.0142], unity: LeftThumbDistal,
     end_site: [0.0251, -0.005, 0.0125]}
  - {name: l_index1, parent: l_wrist, offset: [0.0931, 0.0, 0.0247], unity: LeftIndexProximal}
  - {name: l_index2, parent: l_index1, offset: [0.0437, 0.0, 0.0], unity: LeftIndexIntermediate}
  - {name: l_index3, parent: l_index2, offset: [0.0247, 0.0, 0.0], unity: LeftIndexDistal,
     end_site: [0.019, 0.0, 0.0]}
  - {name: l_middle1, parent: l_wrist, offset: [0.0988, 0.0, 0.0086], unity: LeftMiddleProximal}
  - {name: l_middle2, parent: l_middle1, offset: [0.0456, 0.0, 0.0], unity: LeftMiddleIntermediate}
  - {name: l_middle3, parent: l_middle2, offset: [0.0266, 0.0, 0.0], unity: LeftMiddleDistal,
     end_site: [0.019, 0.0, 0.0]}
  - {name: l_ring1, parent: l_wrist, offset: [0.095, -0.0009, -0.0086], unity: LeftRingProximal}
  - {name: l_ring2, parent: l_ring1, offset: [0.0418, 0.0, 0.0], unity: LeftRingIntermediate}
  - {name: l_ring3, parent: l_ring2, offset: [0.0247, 0.0, 0.0], unity: LeftRingDistal,
     end_site: [0.0171, 0.0, 0.0]}
  - {name: l_pinky1, parent: l_wrist, offset: [0.0855, -0.0029, -0.0238], unity: LeftLittleProximal}
  - {name: l_pinky2, parent: l_pinky1, offset: [0.0323, 0.0, 0.0], unity: LeftLittleIntermediate}
  - {name: l_pinky3, parent: l_pinky2, offset: [0.019, 0.0, 0.0], unity: LeftLittleDistal,
     end_site: [0.0152, 0.0, 0.0]}
  - {name: r_thumb1, parent: r_wrist, offset: [-0.0152, -0.0076, 0.019], unity: RightThumbProximal}
  - {name: r_thumb2, parent: r_thumb1, offset: [-0.0358, -0.0089, 0.0268], unity: RightThumbIntermediate}
  - {name: r_thumb3, parent: r_thumb2, offset: [-0.0284, -0.0057, 0.0142], unity: RightThumbDistal,
     end_site: [-0.0251, -0.005, 0.0125]}
  - {name: r_index1, parent: r_wrist, offset: [-0.0931, 0.0, 0.0247], unity: RightIndexProximal}
  - {name: r_index2, parent: r_index1, offset: [-0.0437, 0.0, 0.0], unity: RightIndexIntermediate}
  - {name: r_index3, parent: r_index2, offset: [-0.0247, 0.0, 0.0], unity: RightIndexDistal,
     end_site: [-0.019, 0.0, 0.0]}
  - {name: r_middle1, parent: r_wrist, offset: [-0.0988, 0.0, 0.0086], unity: RightMiddleProximal}
  - {name: r_middle2, parent: r_middle1, offset: [-0.0456, 0.0, 0.0], unity: RightMiddleIntermediate}
  - {name: r_middle3, parent: r_middle2, offset: [-0.0266, 0.0, 0.0], unity: RightMiddleDistal,
     end_site: [-0.019, 0.0, 0.0]}
  - {name: r_ring1, parent: r_wrist, offset: [-0.095, -0.0009, -0.0086], unity: RightRingProximal}
  - {name: r_ring2, parent: r_ring1, offset: [-0.0418, 0.0, 0.0], unity: RightRingIntermediate}
  - {name: r_ring3, parent: r_ring2, offset: [-0.0247, 0.0, 0.0], unity: RightRingDistal,
     end_site: [-0.0171, 0.0, 0.0]}
  - {name: r_pinky1, parent: r_wrist, offset: [-0.0855, -0.0029, -0.0238], unity: RightLittleProximal}
  - {name: r_pinky2, parent: r_pinky1, offset: [-0.0323, 0.0, 0.0], unity: RightLittleIntermediate}
  - {name: r_pinky3, parent: r_pinky2, offset: [-0.019, 0.0, 0.0], unity: RightLittleDistal,
     end_site: [-0.0152, 0.0, 0.0]}
