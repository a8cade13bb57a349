// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <string>

#include <Eigen/Dense>

#include "pirouette/learn/gplvm.h"

namespace pirouette::learn {

// Reads a headerless numeric CSV (one row per frame). Throws with file:line.
Eigen::MatrixXd readCsvMatrix(const std::string &path);

// The side-by-side benchmark of docs/learning.md: train on the rows whose
// index % every != 0, predict the held-out rows (every `every`-th row, 10 %
// for every = 10) through the back-mapping alone and through a least-squares
// latent fit started from it. RMSE in the units of Y.
struct HeldoutResult {
	double trainSeconds = 0;    // wall
	double trainCpuSeconds = 0; // process CPU time of the training alone
	double fitCpuSeconds = 0;   // process CPU time of the held-out latent fits
	int iterations = 0;
	int evaluations = 0;
	int polishIterations = 0;
	int restarts = 0;
	int reseeds = 0;
	double gradInfNorm = 0;
	double finalObjective = 0;
	double rmseBackMap = 0;
	double rmseFitted = 0;
	double rmseTrain = 0;
	std::string stopReason;
};

HeldoutResult heldoutBenchmark(const Eigen::MatrixXd &Y, const GplvmOptions &options, int every = 10,
			       const GplvmProgress &progress = {});

} // namespace pirouette::learn
