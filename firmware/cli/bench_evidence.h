// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace pirouette::cli {

// `pirouette bench evidence`: the blob fit started from the true pose.
int benchEvidence(int argc, char **argv);

// The same measurement as a function (the accuracy suite's evidence floor):
// for each yaw offset, the fit from the true pose turned by it, over the
// recording's subject frames with ground truth.
struct FitFromTruth {
	float yawRad = 0.f;
	std::vector<float> quality; // per frame
	int lost = 0;
	double centreErrorMm = 0.0; // mean over frames of the mean fitted-vs-true blob centre distance
	// Per blob (blob i is on segment segment[i]): mean centre error, and its
	// systematic part, the mean offset in the bone's frame (mm).
	std::vector<int> segment;
	std::vector<double> blobErrorMm;
	std::vector<Eigen::Vector3f> blobOffsetMm;
	// Only when the recording has the renderer's true masks (mask<i>/,
	// `pirouette sim render --masks`): per camera, the stage's silhouette
	// against the true one as shares of the true foreground (missed =
	// false negatives, extra = false positives), and the same fit run on
	// voxels carved from the TRUE masks (the hull and fit's own floor,
	// without silhouette errors).
	bool haveMasks = false;
	std::vector<double> maskMissed, maskExtra;
	double truthMaskCentreErrorMm = 0.0;
	std::vector<double> truthMaskBlobErrorMm;
};
bool fitFromTruth(const std::string &recording, const std::vector<float> &yaws, std::vector<FitFromTruth> &out,
		  std::string *error);

} // namespace pirouette::cli
