// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "pirouette/learn/gplvm.h"

namespace pirouette::learn {

struct UncertaintyOptions {
	int samples = 100;
	bool includeNoise = true; // sample y from the predictive of y (GP variance + 1/beta)
	uint64_t seed = 1;
	int threads = 1; // points split over threads; results do not depend on it
};

// §5.1: for each latent point x_n (rows of X) draw `samples` feature vectors
// from its predictive distribution N(mean(x_n), var(x_n) I) (scaled units),
// map them back through g and return the covariance of the mapped samples
// (q x q per point).
std::vector<Eigen::MatrixXd> latentCovariances(const GplvmModel &model, const Eigen::MatrixXd &X,
					       const UncertaintyOptions &options = {});

// The same for augmented points [x_t, x_t - x_{t-1}] of one time-ordered
// sequence (rows of X; row 0 uses itself as predecessor, velocity 0): the
// samples of x_t and x_{t-1} are drawn independently and mapped back, the
// covariance is taken over [x_t^s, x_t^s - x_{t-1}^s] (2q x 2q).
std::vector<Eigen::MatrixXd> augmentedCovariances(const GplvmModel &model, const Eigen::MatrixXd &X,
						  const UncertaintyOptions &options = {});

} // namespace pirouette::learn
