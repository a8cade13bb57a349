// SPDX-License-Identifier: Apache-2.0
#pragma once

// The box's health record, published once per second (MQTT, OSC, CAN):
// what the frame loop counts plus what an operator needs to tell a healthy
// kiosk from a silent or a dead one. Fixed size, passed by copy.

#include <cstdint>

namespace pirouette::hal {

enum class BoxState : uint8_t {
	Starting = 0,
	LearningBackground = 1,
	Tracking = 2,
	Lost = 3,      // subject not found (or no subject in the scene)
	NoTrigger = 4, // no trigger edge for longer than the loop's trigger timeout
	Degraded = 5,  // running with cameras or outputs missing
	Stopping = 6,
};

const char *boxStateName(BoxState s); // "starting", "learning_background", ...

struct StageHealth {
	float p50Ms = 0.f, p99Ms = 0.f; // over the last status period
};

// A device's own state, beside what it delivered: a device missing at start
// or gone mid-run is reconnected in the background (with back-off) while the
// box runs on without it.
enum class DeviceState : uint8_t {
	Ok = 0,           // open and streaming
	Reconnecting = 1, // missing (at start or since it vanished): retried with back-off
	Disabled = 2,     // not configured
};

const char *deviceStateName(DeviceState s); // "ok", "reconnecting", "disabled"

struct CameraHealth {
	char name[24] = {};
	uint64_t delivered = 0, dropped = 0, late = 0; // since start
	bool present = false;                          // delivering frames in this period
	DeviceState device = DeviceState::Ok;
	uint64_t reconnects = 0; // times the device came back (reconnected after a loss or a missing start)
};

struct StatusRecord {
	static constexpr int kStages = 6; // acquire, predict, evidence, update, publish, frame
	static constexpr int kMaxCameras = 8;

	int64_t publishNs = 0; // monotonic
	uint64_t uptimeS = 0;
	BoxState state = BoxState::Starting;
	float fps = 0.f; // processed frame sets per second over the period
	StageHealth stages[kStages]{};
	uint64_t frames = 0, deadlineMisses = 0, skippedTriggerSlots = 0, droppedSets = 0, lostFrames = 0;
	uint8_t cameraCount = 0;
	CameraHealth cameras[kMaxCameras]{};
	DeviceState trigger = DeviceState::Ok; // the trigger line (GPIO chip)
	// 0 ok, 1 error-passive, 2 bus-off, 3 absent/disabled, 4 interface down
	// (reconnecting; the CAN frame cannot say it and carries 3)
	uint8_t canState = 0;
	uint64_t canDrops = 0, sinkErrors = 0;
	char modelSlot = '-';      // 'A', 'B', or 'F' (a single file), '-' none
	uint32_t modelVersion = 0; // the image's schema version
	// Which image: the first 16 hex digits of its SHA-256 (as `pirouette
	// model inspect` / `verify` print it) and its creation time (unix s, the
	// time the A/B slots compare).
	char modelId[17] = {};
	uint64_t modelCreatedS = 0;
	uint8_t signatureState = 0; // 0 unsigned/unchecked, 1 verified
	// 0 ok (confirmed, or a single file), 1 trial (installed, not yet
	// confirmed), 2 fallback (running on the other slot: this one was
	// refused -- corrupt, or its trial failed)
	uint8_t modelState = 0;
};

extern const char *const kStageNames[StatusRecord::kStages];

// A buffer this size holds the largest record (8 cameras with the longest
// names and counts, the longest box id); tests/hal/status checks it.
inline constexpr int kStatusJsonMax = 4096;

// The record as one JSON object (no allocation): writes at most n bytes
// including the NUL; returns the length, or -1 if it did not fit.
int formatStatusJson(const StatusRecord &r, const char *boxId, char *out, int n);

} // namespace pirouette::hal
