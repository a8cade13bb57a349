// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::hal {

// Unity humanoid bones (HumanBodyBones names) that the body model drives, in
// the order of PoseMessage::boneQuat. Names are what avatar protocols (VMC)
// send; the mapping from the body model lives in the firmware
// (firmware/humanoid.h, docs/integration.md).
enum HumanoidBone : uint8_t {
	kHips = 0,
	kSpine,
	kChest,
	kNeck,
	kHead,
	kLeftUpperArm,
	kLeftLowerArm,
	kLeftHand,
	kRightUpperArm,
	kRightLowerArm,
	kRightHand,
	kLeftUpperLeg,
	kLeftLowerLeg,
	kLeftFoot,
	kRightUpperLeg,
	kRightLowerLeg,
	kRightFoot,
	kHumanoidBoneCount,
};

inline constexpr const char *kHumanoidBoneNames[kHumanoidBoneCount] = {
	"Hips",         "Spine",    "Chest",         "Neck",          "Head",      "LeftUpperArm",
	"LeftLowerArm", "LeftHand", "RightUpperArm", "RightLowerArm", "RightHand", "LeftUpperLeg",
	"LeftLowerLeg", "LeftFoot", "RightUpperLeg", "RightLowerLeg", "RightFoot",
};

// The tracked pose as it leaves the box. Fixed size, copied by value.
// World frame: that of the rig calibration (rig.yaml), millimetres, Y up.
struct PoseMessage {
	static constexpr int kJointAngles = 19;
	static constexpr int kEvalJoints = 15; // pelvis, thorax, head, l/r shoulder, elbow, wrist, hip, knee, ankle

	uint64_t frameSeq = 0;                      // trigger sequence number of the frame set
	int64_t exposureMidNs = 0;                  // mid-exposure time of the frame set, Clock time base
	int64_t publishNs = 0;                      // when the pose was handed to the sink
	uint32_t status = 0;                        // bit field, see PoseStatus
	float confidence = 0.f;                     // 0..1
	float rootPositionMm[3] = {};               // world frame, mm
	float rootQuat[4] = { 1.f, 0.f, 0.f, 0.f }; // w, x, y, z; body to world
	float jointAnglesRad[kJointAngles] = {};
	float jointsMm[kEvalJoints][3] = {}; // world frame, mm
	uint8_t camerasUsed = 0;
	uint8_t camerasTotal = 0;

	// Humanoid skeleton (HumanoidBone order) for avatar outputs. Rig world
	// frame conventions (right-handed, Y up, mm); the rest pose is the body
	// model's T-pose (facing +Z, left side at +X), where every bone frame is
	// parallel to the world frame. Valid only when bonesValid != 0.
	static constexpr int kBones = kHumanoidBoneCount;
	// Rotation of each bone relative to its parent bone (w, x, y, z); Hips:
	// relative to the world (= rootQuat).
	float boneQuat[kBones][4] = {};
	// Origin of each bone in its parent bone's frame (mm); Hips: in the world
	// (= rootPositionMm).
	float boneOffsetMm[kBones][3] = {};
	uint8_t bonesValid = 0;
};

enum PoseStatus : uint32_t {
	kPoseTracking = 1u << 0,
	kPoseLost = 1u << 1,
	kPoseReacquiring = 1u << 2,
	kPosePartialFrameSet = 1u << 3, // one or more cameras missing in this set
	kPoseDeadlineMiss = 1u << 4,
	kPoseLearningBackground = 1u << 5,
};

// Where poses go (CAN, UDP/OSC, a file). publish() never blocks: a full queue
// drops and counts.
class PoseSink
{
public:
	virtual ~PoseSink() = default;
	virtual const char *name() const = 0;
	virtual Status publish(const PoseMessage &pose) = 0;
};

} // namespace pirouette::hal
