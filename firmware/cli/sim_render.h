// SPDX-License-Identifier: Apache-2.0
#pragma once

// Rendering a recording from the simulated rig (`pirouette sim render`, and
// the accuracy suite's held-out segments): a clip through sim_motion.h into
// the simulated HAL, captured by replay::capture() into a recording
// directory (docs/recording-format.md) with the ground truth.

#include <cstdint>
#include <string>
#include <vector>

#include "sim_motion.h"

namespace pirouette::cli {

struct RenderJob {
	std::vector<std::string> clip; // {"synthetic"}, {a.bvh} or {a.asf, a.amc}
	std::string rigPath;
	std::string out;
	std::string faults;  // sim config file (empty: defaults)
	long long seed = -1; // >= 0 overrides the config's seed
	long long bgFrames = -1;
	double startSeconds = -1; // >= 0: motion.start = round(startSeconds x the rig rate)
	firmware::MotionOptions
		motion; // frames, start, placement, shape; rateHz/background are set from the rig/config
	bool masks = false, bvh = true, force = false;
	bool progress = false; // progress lines on stderr every 2 s (pirouette sim render)
};

struct RenderResult {
	uint64_t rows = 0, background = 0, motionFrames = 0, seed = 0;
	uint64_t startFrame = 0; // first motion frame of the clip (rig rate)
	int cameras = 0;
	double seconds = 0;
	std::vector<uint64_t> dropped, late;
	std::string note; // e.g. the clip moved in Y to stand on the floor
};

// Radius of the disc `--place-seed` places the segment's mean root in: the
// floor area every camera of sim4 and sim5 sees whole (a standing subject
// 1.2 m from the centre is still inside all views).
constexpr double kPlaceRadiusMm = 600.0;

// Throws std::runtime_error (or mocap::ParseError) with a readable reason.
void renderRecording(const RenderJob &job, RenderResult &result);

} // namespace pirouette::cli
