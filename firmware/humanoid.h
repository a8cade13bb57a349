// SPDX-License-Identifier: Apache-2.0
#pragma once

// Body model pose -> Unity humanoid skeleton (hal::HumanoidBone), the local
// bone rotations and offsets that avatar outputs (VMC, the native OSC bone
// messages) carry in hal::PoseMessage. hal knows nothing of the body model,
// so the conversion happens here, once per tracked frame.
//
// Rest pose: the body model's T-pose (θ = 0, identity root): facing +Z, left
// side at +X, arms sideways, legs straight down, every segment frame
// parallel to the world. The humanoid bones' rest frames are those segment
// frames, so a bone's local rotation is its segment's rotation relative to
// the parent segment (the product of its DOF rotations, docs/body-model.md).
// Bones the body model has no joint for (Chest, Neck, Head; Hand; Foot) are
// rigid on their parent: identity local rotation.
//
// Mapping (segment -> bone, parent bone):
//   pelvis -> Hips (world), torso -> Spine (Hips), Chest (Spine, rigid),
//   Neck (Chest, rigid, at the neck base), Head (Neck, rigid),
//   l_upper_arm -> LeftUpperArm (Chest), l_forearm -> LeftLowerArm,
//   l_hand -> LeftHand, l_thigh -> LeftUpperLeg (Hips), l_shin ->
//   LeftLowerLeg, l_foot -> LeftFoot; right side alike.
// Chest sits half way from the spine joint to the neck base; Head at
// kHeadPivot of the way from the neck base to the head top (the body model
// has one rigid head-and-neck segment; avatars have a neck bone).

#include <array>
#include <cstdint>

#include "pirouette/body/body_model.h"
#include "pirouette/hal/pose_sink.h"

namespace pirouette::firmware {

inline constexpr float kChestFraction = 0.5f; // of torso origin -> neck base
inline constexpr float kHeadPivot = 0.4f;     // of neck base -> head top

// Parent bone of each humanoid bone (-1: Hips, relative to the world).
inline constexpr std::array<int8_t, hal::kHumanoidBoneCount> kHumanoidParent{ {
	-1, // Hips
	hal::kHips,
	hal::kSpine,
	hal::kChest,
	hal::kNeck, // Spine, Chest, Neck, Head
	hal::kChest,
	hal::kLeftUpperArm,
	hal::kLeftLowerArm,
	hal::kChest,
	hal::kRightUpperArm,
	hal::kRightLowerArm,
	hal::kHips,
	hal::kLeftUpperLeg,
	hal::kLeftLowerLeg,
	hal::kHips,
	hal::kRightUpperLeg,
	hal::kRightLowerLeg,
} };

// Fills boneQuat, boneOffsetMm and bonesValid of `out` from the pose and the
// subject's geometry. Allocation-free, no exceptions (frame loop).
void fillHumanoid(const body::BodyModelF &model, const body::Pose<float> &pose, hal::PoseMessage &out);

} // namespace pirouette::firmware
