// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::hal {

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
};

enum PoseStatus : uint32_t {
	kPoseTracking = 1u << 0,
	kPoseLost = 1u << 1,
	kPoseReacquiring = 1u << 2,
	kPosePartialFrameSet = 1u << 3, // one or more cameras missing in this set
	kPoseDeadlineMiss = 1u << 4,
	kPoseLearningBackground = 1u << 5,
	// The tracker judges the motion to be outside its model (the pose is
	// published but should not be trusted as the model's motion).
	kPoseOutOfModel = 1u << 6,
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
