// SPDX-License-Identifier: Apache-2.0
#pragma once

// The simulator's config (OpenCV FileStorage YAML, parsed once at init):
// timing, image quality and fault injection. Frame numbers in faults are
// trigger slots k (slot k fires at 1 s + k / frame_rate on the virtual clock;
// k is the trigger_seq of frames.csv). See docs/simulator.md for the format.

#include <cstdint>
#include <string>
#include <vector>

#include "pirouette/common/status.h"

namespace pirouette::sim {

struct FrameWindow {
	int64_t from = -1; // first slot (inclusive), -1 = never
	int64_t to = -1;   // last slot (exclusive), -1 = forever
	bool contains(uint64_t k) const
	{
		return from >= 0 && static_cast<int64_t>(k) >= from && (to < 0 || static_cast<int64_t>(k) < to);
	}
};

struct ExposureJump {
	uint64_t frame = 0; // from this slot on...
	double gain = 1.0;  // ...the camera's exposure x gain (until the next jump)
};

struct CameraSimConfig {
	double offsetUs = 0.0; // exposure start after the trigger edge
	double jitterUs = 0.0; // std-dev of extra per-frame timing jitter
	double exposureMs = 8.0;
	double readoutMs = 6.0;       // after exposure end, until the buffer is dequeueable
	double noiseSigma = -1.0;     // grey levels; < 0: the global value
	double dropProbability = 0.0; // independent per frame
	std::vector<uint64_t> dropFrames;
	double lateProbability = 0.0;
	std::vector<uint64_t> lateFrames;
	double lateMs = 50.0;                    // extra delivery delay of a late frame
	FrameWindow dead;                        // camera gone (dequeue: -ENODEV) in [from, to)
	std::vector<ExposureJump> exposureJumps; // sorted by frame
	FrameWindow noiseBurst;                  // noise x noiseBurstFactor in this window
	double noiseBurstFactor = 4.0;
};

struct OccluderConfig {
	FrameWindow active;                  // slots in which it is in the scene
	float a[3] = { -900.f, 0.f, 900.f }; // capsule ends, world mm at `active.from`
	float b[3] = { -900.f, 1900.f, 900.f };
	float radiusMm = 180.f;
	float velocityMmS[3] = { 0.f, 0.f, 0.f }; // moves at this speed
	uint8_t rgb[3] = { 120, 80, 50 };
};

struct SimConfig {
	uint64_t seed = 1;
	double noiseSigma = 2.0;        // sensor noise, grey levels (std-dev)
	double illuminationDrift = 0.0; // amplitude of the slow gain drift (0.05 = +-5 %)
	double driftPeriodS = 20.0;
	bool shadows = true;
	double shadowStrength = 0.45;
	int backgroundFrames = 30; // empty-scene slots before the subject appears
	// Trigger faults.
	std::vector<uint64_t> missedPulses;
	double missProbability = 0.0;
	std::vector<CameraSimConfig> cameras; // one per rig camera (init() resizes)
	OccluderConfig occluder;
};

// Reads `path` into `out` for a rig of `cameraCount` cameras. Unknown keys
// are errors (a typo must not silently disable a fault). The message names
// the file and field.
Status loadSimConfig(const std::string &path, int cameraCount, SimConfig &out, std::string *error = nullptr);

} // namespace pirouette::sim
