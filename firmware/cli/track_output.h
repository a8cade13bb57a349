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
// Everything is written into a fresh temp sibling (mkdtemp: DIR.tmp-XXXXXX)
// and renamed onto DIR at the end, so a failed run never leaves a half-written
// DIR. An existing DIR that is not an empty directory is refused unless
// `force`; even then never when DIR is (or contains) one of the protected
// paths (the input recording, the working directory), is a parent of one, or
// is "/". With force the old DIR is moved aside, the new one renamed in, and
// the old one removed only after that succeeded.

#include <string>
#include <vector>

#include "pirouette/replay/replay.h"

#include "loop_replay.h"

namespace pirouette::cli {

struct TrackOutputOptions {
	std::string summaryJson;
	bool force = false;                      // --force: replace an existing non-empty DIR
	std::vector<std::string> protectedPaths; // never replaced, nor any directory holding them
	// Overlays of every overlayEvery-th tracked frame over the recording's
	// images (nullptr or 0: none).
	const replay::Recording *overlayFrom = nullptr;
	int overlayEvery = 0;
};

// Checks that outDir may be written (see above); the working directory is
// always protected. Called before a run, so a refusal costs no tracking time,
// and again by writeTrackOutputs.
bool checkOutputTarget(const std::string &outDir, const TrackOutputOptions &opt, std::string *error);

bool writeTrackOutputs(const std::string &outDir, const TrackRunResult &res, const TrackOutputOptions &opt,
		       std::string *error);

} // namespace pirouette::cli
