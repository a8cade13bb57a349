# SPDX-License-Identifier: Apache-2.0
# Joint table of the 19-DOF body model (paper §3). The code's table is
# pirouette::body::kDofs / kSegments in tracker/body/include/pirouette/body/body_model.h;
# tests/tracker/body/fk_test.cpp checks that this file matches it. See docs/body-model.md.
#
# A DOF rotates `segment` relative to `parent` about `axis` (of the frame after the
# previous DOF of the same segment) by sign * theta; a segment's rotation is the
# product of its DOFs in table order. At theta = 0 the model stands in a T-pose
# facing +Z, left side +X, Y up (world frame: mm, Y up, floor at Y = 0).
# Limits: CMU ASF limits widened to the range of the shared clips; degrees.
# clampToLimits leaves full-circle DOFs (shoulders) alone.
dofs:
  - { index: 0, name: spine_x, segment: torso, parent: pelvis, axis: X, sign: 1, min_deg: -80, max_deg: 100 }
  - { index: 1, name: spine_z, segment: torso, parent: pelvis, axis: Z, sign: 1, min_deg: -60, max_deg: 60 }
  - { index: 2, name: spine_y, segment: torso, parent: pelvis, axis: Y, sign: 1, min_deg: -60, max_deg: 60 }
  - { index: 3, name: l_shoulder_z, segment: l_upper_arm, parent: torso, axis: Z, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 4, name: l_shoulder_y, segment: l_upper_arm, parent: torso, axis: Y, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 5, name: l_shoulder_x, segment: l_upper_arm, parent: torso, axis: X, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 6, name: l_elbow, segment: l_forearm, parent: l_upper_arm, axis: Y, sign: -1, min_deg: -10, max_deg: 170 }
  - { index: 7, name: r_shoulder_z, segment: r_upper_arm, parent: torso, axis: Z, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 8, name: r_shoulder_y, segment: r_upper_arm, parent: torso, axis: Y, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 9, name: r_shoulder_x, segment: r_upper_arm, parent: torso, axis: X, sign: 1, min_deg: -180, max_deg: 180 }
  - { index: 10, name: r_elbow, segment: r_forearm, parent: r_upper_arm, axis: Y, sign: 1, min_deg: -10, max_deg: 170 }
  - { index: 11, name: l_hip_x, segment: l_thigh, parent: pelvis, axis: X, sign: 1, min_deg: -180, max_deg: 60 }
  - { index: 12, name: l_hip_z, segment: l_thigh, parent: pelvis, axis: Z, sign: 1, min_deg: -70, max_deg: 120 }
  - { index: 13, name: l_hip_y, segment: l_thigh, parent: pelvis, axis: Y, sign: 1, min_deg: -90, max_deg: 90 }
  - { index: 14, name: l_knee, segment: l_shin, parent: l_thigh, axis: X, sign: 1, min_deg: -10, max_deg: 170 }
  - { index: 15, name: r_hip_x, segment: r_thigh, parent: pelvis, axis: X, sign: 1, min_deg: -180, max_deg: 60 }
  - { index: 16, name: r_hip_z, segment: r_thigh, parent: pelvis, axis: Z, sign: 1, min_deg: -120, max_deg: 70 }
  - { index: 17, name: r_hip_y, segment: r_thigh, parent: pelvis, axis: Y, sign: 1, min_deg: -90, max_deg: 90 }
  - { index: 18, name: r_knee, segment: r_shin, parent: r_thigh, axis: X, sign: 1, min_deg: -10, max_deg: 170 }
segments:
  - { name: pelvis, parent: none, dofs: 0 }
  - { name: torso, parent: pelvis, dofs: 3 }
  - { name: head, parent: torso, dofs: 0 }
  - { name: l_upper_arm, parent: torso, dofs: 3 }
  - { name: l_forearm, parent: l_upper_arm, dofs: 1 }
  - { name: l_hand, parent: l_forearm, dofs: 0 }
  - { name: r_upper_arm, parent: torso, dofs: 3 }
  - { name: r_forearm, parent: r_upper_arm, dofs: 1 }
  - { name: r_hand, parent: r_forearm, dofs: 0 }
  - { name: l_thigh, parent: pelvis, dofs: 3 }
  - { name: l_shin, parent: l_thigh, dofs: 1 }
  - { name: l_foot, parent: l_shin, dofs: 0 }
  - { name: r_thigh, parent: pelvis, dofs: 3 }
  - { name: r_shin, parent: r_thigh, dofs: 1 }
  - { name: r_foot, parent: r_shin, dofs: 0 }
eval_joints: [pelvis, thorax, head, l_shoulder, r_shoulder, l_elbow, r_elbow, l_wrist, r_wrist, l_hip, r_hip, l_knee, r_knee, l_ankle, r_ankle]
