// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/uncertainty.h"

#include <random>

#include "parallel.h"

namespace pirouette::learn {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Samples in scaled feature space mapped back through g: S x q.
MatrixXd mappedSamples(const GplvmModel &model, const VectorXd &x, const UncertaintyOptions &o, std::mt19937_64 &rng)
{
	const MatrixXd xs = x.transpose();
	const VectorXd k =
		((rbf(xs, model.U, model.kernel.gamma) * model.kernel.alpha).array() + model.kernel.bias).transpose();
	const VectorXd mean = model.meanWeights.transpose() * k;
	double var = std::max(0.0, model.kernel.alpha + model.kernel.bias - k.dot(model.varWeights * k));
	if (o.includeNoise)
		var += 1.0 / model.kernel.beta;
	const double sd = std::sqrt(var);
	std::normal_distribution<double> n01(0, 1);
	MatrixXd ys(o.samples, mean.size());
	for (Eigen::Index j = 0; j < ys.cols(); ++j)
		for (Eigen::Index i = 0; i < ys.rows(); ++i)
			ys(i, j) = mean[j] + sd * n01(rng);
	return rbf(ys, model.Y, model.bcGamma) * model.bcWeights;
}

MatrixXd covariance(const MatrixXd &s)
{
	const MatrixXd c = s.rowwise() - s.colwise().mean();
	return c.transpose() * c / std::max<double>(1, static_cast<double>(s.rows()) - 1);
}

} // namespace

namespace {

// Mapped samples of every row of X; the draws of row n come from a generator
// seeded with (seed, n), so the result does not depend on the thread count.
std::vector<MatrixXd> allMappedSamples(const GplvmModel &model, const MatrixXd &X, const UncertaintyOptions &o)
{
	std::vector<MatrixXd> out(static_cast<size_t>(X.rows()));
	parallelRanges(X.rows(), o.threads, [&](Eigen::Index begin, Eigen::Index end) {
		for (Eigen::Index n = begin; n < end; ++n) {
			std::seed_seq seq{ o.seed, static_cast<uint64_t>(n) };
			std::mt19937_64 rng(seq);
			out[static_cast<size_t>(n)] = mappedSamples(model, X.row(n).transpose(), o, rng);
		}
	});
	return out;
}

} // namespace

std::vector<MatrixXd> latentCovariances(const GplvmModel &model, const MatrixXd &X, const UncertaintyOptions &o)
{
	const std::vector<MatrixXd> samples = allMappedSamples(model, X, o);
	std::vector<MatrixXd> out;
	out.reserve(X.rows());
	for (const MatrixXd &s : samples)
		out.push_back(covariance(s));
	return out;
}

std::vector<MatrixXd> augmentedCovariances(const GplvmModel &model, const MatrixXd &X, const UncertaintyOptions &o)
{
	const std::vector<MatrixXd> samples = allMappedSamples(model, X, o);
	std::vector<MatrixXd> out;
	out.reserve(X.rows());
	const Eigen::Index q = X.cols();
	for (size_t n = 0; n < samples.size(); ++n) {
		// The samples of x_t also serve as the predecessor of the next pair:
		// within each pair the two draws are still independent.
		const MatrixXd &cur = samples[n];
		MatrixXd aug(cur.rows(), 2 * q);
		aug.leftCols(q) = cur;
		aug.rightCols(q) = n == 0 ? MatrixXd::Zero(cur.rows(), q) : MatrixXd(cur - samples[n - 1]);
		out.push_back(covariance(aug));
	}
	return out;
}

} // namespace pirouette::learn
