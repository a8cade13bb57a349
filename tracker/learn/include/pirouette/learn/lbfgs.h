// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <functional>
#include <string>

#include <Eigen/Dense>

namespace pirouette::learn {

// Limited-memory BFGS (Nocedal & Wright 2006, alg. 7.4/7.5) with a line search
// satisfying the strong Wolfe conditions (alg. 3.5 + zoom 3.6, safeguarded
// cubic interpolation). Hand-written rather than taken from Debian: see
// docs/learning.md ("Optimiser").
struct LbfgsOptions {
	int memory = 10;
	int maxIterations = 1000;
	int maxEvaluations = 0;      // 0: 4 * maxIterations
	double gradTolerance = 1e-6; // stop when |g|_inf <= gradTolerance * max(1, |x|_inf)
	double relTolerance = 1e-10; // stop when |f_k - f_{k+1}| <= relTolerance * max(1, |f|)
	double c1 = 1e-4;            // sufficient decrease
	double c2 = 0.9;             // curvature
	int maxLineSearch = 30;
};

// Stop rule, checked in this order before each iteration and after each
// accepted step:
//   "gradient tolerance"   |g|_inf <= gradTolerance * max(1, |x|_inf)
//   "max iterations" / "max evaluations"
//   "relative decrease"    f_k - f_{k+1} <= relTolerance * max(1, |f_{k+1}|)
//   "no decrease along steepest descent"  a line search found no
//                          sufficient decrease, and neither did the one
//                          restarted from the same (best) point with an empty
//                          memory (f is at its numerical floor along -g)
//   "stopped by callback"
// A failed line search is therefore never an end by itself: it restarts the
// memory (counted in restarts).
struct LbfgsResult {
	double f = 0;
	double gradInfNorm = 0; // |g|_inf at the returned point
	int iterations = 0;
	int evaluations = 0;
	int restarts = 0; // memory restarts after a failed line search
	std::string stopReason;
};

// Objective: returns f(x) and writes the gradient into grad (already sized).
using Objective = std::function<double(const Eigen::VectorXd &x, Eigen::VectorXd &grad)>;
// Called after each accepted iteration; return false to stop early.
using IterationCallback = std::function<bool(int iteration, double f, const Eigen::VectorXd &x)>;

// Minimises f from x (updated in place). Non-finite values during the line
// search shrink the step; a non-finite value at the start is a failure
// (stopReason says so, f is NaN).
LbfgsResult minimizeLbfgs(const Objective &f, Eigen::VectorXd &x, const LbfgsOptions &options = {},
			  const IterationCallback &callback = {});

} // namespace pirouette::learn
