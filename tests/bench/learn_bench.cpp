// SPDX-License-Identifier: Apache-2.0
// Objective + analytic gradient of the sparse back-constrained GPLVM (DTC,
// eq. (1)-(2)) on the CMU 01_01 matrix (688 x 56 at 30 fps): one call is what
// L-BFGS pays per evaluation. Args: M pseudo-inputs, q.
#include <random>

#include <benchmark/benchmark.h>

#include "pirouette/learn/cluster.h"
#include "pirouette/learn/gplvm.h"
#include "pirouette/learn/heldout.h"

using namespace pirouette::learn;

namespace {

const Eigen::MatrixXd &matrix()
{
	static const Eigen::MatrixXd Y = [] {
		Eigen::MatrixXd y = readCsvMatrix(std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/cmu_01_01_30fps.csv");
		y = y.rowwise() - y.colwise().mean();
		return Eigen::MatrixXd(y / std::sqrt(y.squaredNorm() / static_cast<double>(y.size())));
	}();
	return Y;
}

void BM_DtcObjectiveGradient(benchmark::State &state)
{
	// One thread: the training default (OpenMP GEMMs do not pay at this size, docs/learning.md).
	Eigen::setNbThreads(1);
	const int m = static_cast<int>(state.range(0)), q = static_cast<int>(state.range(1));
	const Eigen::MatrixXd &Y = matrix();
	const Eigen::MatrixXd Kbc = rbf(Y, Y, 0.02);
	const DtcObjective obj(Y, &Kbc, q, m);
	const Eigen::MatrixXd A = Eigen::MatrixXd::Random(Y.rows(), q) * 0.01;
	const Eigen::MatrixXd X = Kbc * A;
	Eigen::MatrixXd U(m, q);
	for (int j = 0; j < m; ++j)
		U.row(j) = X.row(j * Y.rows() / m);
	const Eigen::VectorXd theta = obj.pack(A, U, {});
	Eigen::VectorXd g;
	for (auto _ : state)
		benchmark::DoNotOptimize(obj.evaluate(theta, &g));
	state.counters["N"] = static_cast<double>(Y.rows());
}

// One EM iteration of clustering with uncertainty (E-step over all N x K
// pairs N(mu_m, Sigma_m + C_n), M-step eq. (3) + exact eq. (4)) in the dance
// config's augmented space d = 10. Args: N points, K components, threads.
void BM_ClusterEmIteration(benchmark::State &state)
{
	const int n = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1)), d = 10;
	std::mt19937 rng(1);
	std::normal_distribution<double> n01(0, 1);
	Eigen::MatrixXd X(n, d);
	std::vector<Eigen::MatrixXd> C;
	for (int i = 0; i < n; ++i) {
		// Points along a closed curve with wide, anisotropic uncertainty, as g gives.
		const double t = 2 * M_PI * i / n;
		for (int j = 0; j < d; ++j)
			X(i, j) = std::sin((j + 1) * t + j) + 0.05 * n01(rng);
		Eigen::MatrixXd a(d, d);
		for (int r = 0; r < d; ++r)
			for (int c = 0; c < d; ++c)
				a(r, c) = 0.1 * n01(rng);
		C.push_back(a * a.transpose() + 1e-3 * Eigen::MatrixXd::Identity(d, d));
	}
	ClusterOptions o;
	o.annihilate = false;
	o.covIterations = 1;
	o.threads = static_cast<int>(state.range(2));
	const Mixture init = initialMixture(X, k, 1);
	for (auto _ : state) {
		Mixture mix = init;
		benchmark::DoNotOptimize(emIteration(X, C, mix, o));
	}
	state.counters["pairs"] = static_cast<double>(n) * k;
}

} // namespace

BENCHMARK(BM_ClusterEmIteration)
	->Args({ 6000, 40, 1 })
	->Args({ 6000, 40, 2 })
	->Unit(benchmark::kMillisecond)
	->UseRealTime();
BENCHMARK(BM_DtcObjectiveGradient)->Args({ 100, 3 })->Args({ 200, 3 })->Args({ 200, 5 })->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
