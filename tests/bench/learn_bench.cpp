// SPDX-License-Identifier: Apache-2.0
// Objective + analytic gradient of the sparse back-constrained GPLVM (DTC,
// eq. (1)-(2)) on the CMU 01_01 matrix (688 x 56 at 30 fps): one call is what
// L-BFGS pays per evaluation. Args: M pseudo-inputs, q.
#include <benchmark/benchmark.h>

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

} // namespace

BENCHMARK(BM_DtcObjectiveGradient)->Args({100, 3})->Args({200, 3})->Args({200, 5})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
