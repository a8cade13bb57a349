// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirouette/hal/pose_sink.h"
#include "pirouette/hal/status.h"

namespace pirouette::socketcan {

// A classic CAN frame, independent of <linux/can.h> so the encoder is plain
// portable code (the candump sink and the tests use it too).
struct CanFrame {
	uint32_t id = 0; // 11-bit standard identifier
	uint8_t len = 0;
	uint8_t data[8] = {};
};

// Layout (config/can/pirouette.dbc is the authority; keep the two in step):
//   0x300 header, 0x301 time, 0x302 root position, 0x303 root quaternion,
//   0x310..0x316 joint angles (3 per frame), 0x320..0x32E joint positions.
inline constexpr uint32_t kIdHeader = 0x300;
inline constexpr uint32_t kIdTime = 0x301;
inline constexpr uint32_t kIdRootPos = 0x302;
inline constexpr uint32_t kIdRootQuat = 0x303;
inline constexpr uint32_t kIdAngles = 0x310;
inline constexpr uint32_t kIdJoints = 0x320;
inline constexpr uint32_t kIdStatus = 0x340; // box health, once per second (hal::StatusRecord)
inline constexpr int kAngleFrames = (hal::PoseMessage::kJointAngles + 2) / 3;
inline constexpr int kFramesPerPose = 4 + kAngleFrames + hal::PoseMessage::kEvalJoints;
static_assert(kFramesPerPose == 26, "DBC layout has 26 frames per pose");

// Encodes one pose into kFramesPerPose frames (in transmit order). sinkDrops
// is the sender's dropped-frame counter (health, sent modulo 256).
void encodePose(const hal::PoseMessage &pose, uint64_t sinkDrops, CanFrame *out);

// Encodes the 1 Hz health record into the one PIR_STATUS frame: state,
// model slot and signature, fps (0.1), cameras present/total, deadline
// misses and skipped trigger slots (modulo their widths), CAN state, uptime
// in minutes (saturating).
void encodeStatus(const hal::StatusRecord &r, CanFrame &out);

// Intel (little-endian) signal packing as DBC "@1" defines it; exposed for
// tests and tools.
void putBits(uint8_t *data, unsigned start, unsigned len, uint64_t raw);

} // namespace pirouette::socketcan
