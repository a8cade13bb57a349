// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/cluster.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

using namespace pirouette::learn;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Three well-separated 2-D blobs.
MatrixXd blobs(int perBlob, unsigned seed, std::vector<int> *truth = nullptr)
{
	std::mt19937 rng(seed);
	std::normal_distribution<double> n01(0, 1);
	const double cx[3] = { 0, 6, 0 }, cy[3] = { 0, 0, 6 }, sx[3] = { 1.0, 0.5, 0.8 }, sy[3] = { 0.5, 1.0, 0.8 };
	MatrixXd X(3 * perBlob, 2);
	for (int b = 0; b < 3; ++b)
		for (int i = 0; i < perBlob; ++i) {
			X.row(b * perBlob + i) << cx[b] + sx[b] * n01(rng), cy[b] + sy[b] * n01(rng);
			if (truth)
				truth->push_back(b);
		}
	return X;
}

// Textbook EM for a Gaussian mixture, written independently of the library.
void referenceEm(const MatrixXd &X, Mixture &mix, int iterations)
{
	const Eigen::Index n = X.rows(), d = X.cols();
	const int k = mix.size();
	for (int it = 0; it < iterations; ++it) {
		MatrixXd R(n, k);
		for (int m = 0; m < k; ++m) {
			const MatrixXd inv = mix.covs[m].inverse();
			const double norm = 1.0 / std::sqrt(std::pow(2 * M_PI, d) * mix.covs[m].determinant());
			for (Eigen::Index i = 0; i < n; ++i) {
				const VectorXd e = (X.row(i) - mix.means.row(m)).transpose();
				R(i, m) = mix.weights[m] * norm * std::exp(-0.5 * e.dot(inv * e));
			}
		}
		R.array().colwise() /= R.rowwise().sum().array();
		for (int m = 0; m < k; ++m) {
			const double nm = R.col(m).sum();
			mix.weights[m] = nm / n;
			mix.means.row(m) = (R.col(m).transpose() * X) / nm;
			MatrixXd S = MatrixXd::Zero(d, d);
			for (Eigen::Index i = 0; i < n; ++i) {
				const VectorXd e = (X.row(i) - mix.means.row(m)).transpose();
				S += R(i, m) * e * e.transpose();
			}
			mix.covs[m] = S / nm;
		}
	}
}

} // namespace

TEST(Cluster, ZeroUncertaintyEqualsPlainEm)
{
	const MatrixXd X = blobs(60, 1);
	const Mixture init = initialMixture(X, 4, 7);
	Mixture ref = init;
	referenceEm(X, ref, 25);

	// Explicit zero covariances: exercises eq. (3) and the eq. (4) linear system.
	const std::vector<MatrixXd> zeros(X.rows(), MatrixXd::Zero(2, 2));
	ClusterOptions o;
	o.annihilate = false;
	o.regularization = 0;
	o.minResponsibility = 0;
	o.covIterations = 2;
	Mixture mine = init, plain = init;
	for (int it = 0; it < 25; ++it) {
		emIteration(X, zeros, mine, o);
		emIteration(X, {}, plain, o);
	}
	ASSERT_EQ(mine.size(), ref.size());
	for (int m = 0; m < ref.size(); ++m) {
		EXPECT_NEAR(mine.weights[m], ref.weights[m], 1e-9);
		EXPECT_LT((mine.means.row(m) - ref.means.row(m)).norm(), 1e-9);
		EXPECT_LT((mine.covs[m] - ref.covs[m]).norm(), 1e-9);
		EXPECT_LT((plain.covs[m] - ref.covs[m]).norm(), 1e-9);
	}
}

TEST(Cluster, CovarianceEquationSolvedExactly)
{
	// One component, fixed responsibilities: the eq. (3)/(4) fixed point must
	// satisfy eq. (4) to round-off when alternated to convergence.
	std::mt19937 rng(3);
	std::normal_distribution<double> n01(0, 1);
	const int n = 200, d = 3;
	MatrixXd X(n, d);
	std::vector<MatrixXd> C;
	for (int i = 0; i < n; ++i) {
		X.row(i) << 2 * n01(rng), n01(rng), 0.5 * n01(rng) + X(i, 0) * 0.3;
		const MatrixXd a = MatrixXd::Random(d, d) * 0.2;
		C.push_back(a * a.transpose());
	}
	Mixture mix = initialMixture(X, 1, 1);
	ClusterOptions o;
	o.annihilate = false;
	o.covIterations = 50;
	o.regularization = 0;
	emIteration(X, C, mix, o);
	const MatrixXd S = mix.covs[0];
	const VectorXd mu = mix.means.row(0).transpose();
	MatrixXd lhs = MatrixXd::Zero(d, d), rhs = MatrixXd::Zero(d, d);
	for (int i = 0; i < n; ++i) {
		const MatrixXd Ai = (S + C[i]).inverse();
		const VectorXd e = X.row(i).transpose() - mu;
		lhs += Ai * S * Ai;
		rhs += Ai * (e * e.transpose() - C[i]) * Ai;
	}
	EXPECT_LT((lhs - rhs).norm(), 1e-8 * rhs.norm());
	// Uncertain points: the component covariance is smaller than the raw spread.
	const MatrixXd raw = (X.rowwise() - X.colwise().mean()).transpose() * (X.rowwise() - X.colwise().mean()) / n;
	EXPECT_LT(S.trace(), raw.trace());
}

TEST(Cluster, FigueiredoJainFindsThreeBlobs)
{
	std::vector<int> truth;
	const MatrixXd X = blobs(150, 2, &truth);
	ClusterOptions o;
	o.maxComponents = 12;
	const ClusterResult r = fitMixture(X, {}, o);
	EXPECT_EQ(r.mixture.size(), 3);
	// Labels agree with the truth up to a permutation.
	const std::vector<int> lab = assignLabels(X, {}, r.mixture);
	for (int b = 0; b < 3; ++b)
		for (int i = 1; i < 150; ++i)
			EXPECT_EQ(lab[b * 150 + i], lab[b * 150]);
}

TEST(Cluster, UncertaintyDownweightsNoisyPoints)
{
	// A tight blob plus a few far, very uncertain points: with their C_n the
	// mean barely moves, without it it is dragged towards them.
	MatrixXd X = blobs(100, 4).topRows(100);
	std::vector<MatrixXd> C(100, 0.01 * MatrixXd::Identity(2, 2));
	X.conservativeResize(110, 2);
	for (int i = 100; i < 110; ++i) {
		X.row(i) << 5, 5;
		C.push_back(400 * MatrixXd::Identity(2, 2));
	}
	ClusterOptions o;
	o.annihilate = false;
	o.maxComponents = 1;
	const ClusterResult withC = fitMixture(X, C, o);
	const ClusterResult without = fitMixture(X, {}, o);
	EXPECT_LT(withC.mixture.means.row(0).norm(), 0.3);
	EXPECT_GT(without.mixture.means.row(0).norm(), 0.5);
}
