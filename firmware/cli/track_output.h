// SPDX-License-Identifier: Apache-2.0
#pragma once

// The output directory of an offline tracking run, shared by `pirouette
// track` and `pirouette track2d`:
//   DIR/poses.csv     frame,joint,x,y,z (mm) of the tracked frames -- the layout of groundtruth.csv
//   DIR/poses.bvh     the tracked 19-DOF motion (mocap's BVH writer; lost frames repeat the last pose)
//   DIR/errors.csv    per frame with ground truth: tracked, confidence, mean and max 3-D error
//   DIR/errors.png    the same over time (with ground truth only)
//   DIR/summary.json  the caller's summary
//   DIR/overlay/      PNGs of the tracked skeleton over each camera (optional)
// Everything is written into DIR.tmp-<pid> and renamed onto DIR at the end,
// so a failed run never leaves a half-written DIR.

#include <string>

#include "pirouette/replay/replay.h"

#include "loop_replay.h"

namespace pirouette::cli {

struct TrackOutputOptions {
	std::string summaryJson;
	// Overlays of every overlayEvery-th tracked frame over the recording's
	// images (nullptr or 0: none).
	const replay::Recording *overlayFrom = nullptr;
	int overlayEvery = 0;
};

bool writeTrackOutputs(const std::string &outDir, const TrackRunResult &res, const TrackOutputOptions &opt,
		       std::string *error);

} // namespace pirouette::cli
