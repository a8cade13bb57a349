// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace pirouette::learn {

struct Mixture {
	Eigen::VectorXd weights;           // K
	Eigen::MatrixXd means;             // K x d
	std::vector<Eigen::MatrixXd> covs; // K of d x d
	int size() const { return static_cast<int>(weights.size()); }
};

// Clustering with uncertainty (§5.1): point n under component m is
// N(mu_m, Sigma_m + C_n). Empty C means all C_n = 0 (plain EM).
struct ClusterOptions {
	int maxComponents = 30; // Figueiredo-Jain start
	int minComponents = 1;
	int maxIterations = 300;         // EM iterations of the first run (k = maxComponents)
	int descentIterations = 40;      // EM iterations after each annihilation (warm start)
	double tolerance = 1e-5;         // relative change of the cost that ends one EM run
	int covIterations = 3;           // alternations of eq. (3) and eq. (4) per M-step
	double regularization = 1e-3;    // eigenvalue floor of each Sigma_m, relative to the mean data variance
	double minResponsibility = 1e-5; // points below it are skipped in the M-step sums
	bool annihilate = true;          // Figueiredo & Jain 2002 weight update + MML model selection
	uint64_t seed = 1;
	int threads = 1; // E-step (by point) and M-step (by component) threads; results do not depend on it
};

struct ClusterResult {
	Mixture mixture;
	double messageLength = 0; // MML cost of the chosen mixture (annihilate) or -loglik
	double logLikelihood = 0;
	int iterations = 0;                                     // total EM iterations
	std::vector<std::pair<int, double>> lengthByComponents; // (k, MML cost) at each k visited
};

// Log-density of every point under every component: N x K (without weights).
// Dimension at most 16 (2q, q <= 8).
Eigen::MatrixXd componentLogDensities(const Eigen::MatrixXd &X, const std::vector<Eigen::MatrixXd> &C,
				      const Mixture &mix, int threads = 1);

// One EM iteration from `mix` (in place); returns the log-likelihood before the
// update. With annihilate the weights follow Figueiredo & Jain (eq. (17) of
// their paper: max(0, n_m - N_par/2)) and zero-weight components are removed.
double emIteration(const Eigen::MatrixXd &X, const std::vector<Eigen::MatrixXd> &C, Mixture &mix,
		   const ClusterOptions &options);

// Initial mixture: k means chosen by k-means++ seeding (deterministic in
// seed), equal weights, covariances (tr(cov(X)) / (10 d)) I.
Mixture initialMixture(const Eigen::MatrixXd &X, int k, uint64_t seed);

// Full fit: from options.maxComponents down to minComponents, annihilating
// unsupported components; returns the mixture with minimum message length.
// Without annihilate: plain EM with k = maxComponents until convergence.
// progress(k, EM iterations of that run, message length) after each run.
using ClusterProgress = std::function<void(int components, int iterations, double cost)>;
ClusterResult fitMixture(const Eigen::MatrixXd &X, const std::vector<Eigen::MatrixXd> &C, const ClusterOptions &options,
			 const ClusterProgress &progress = {});

// Most probable component of each point (under N(mu, Sigma + C_n) if given).
std::vector<int> assignLabels(const Eigen::MatrixXd &X, const std::vector<Eigen::MatrixXd> &C, const Mixture &mix,
			      int threads = 1);

} // namespace pirouette::learn
