// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/uncertainty.h"

#include <random>

namespace pirouette::learn {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Samples in scaled feature space mapped back through g: S x q.
MatrixXd mappedSamples(const GplvmModel &model, const VectorXd &x, const UncertaintyOptions &o, std::mt19937_64 &rng)
{
	const MatrixXd xs = x.transpose();
	const VectorXd k = ((rbf(xs, model.U, model.kernel.gamma) * model.kernel.alpha).array() + model.kernel.bias).transpose();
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

std::vector<MatrixXd> latentCovariances(const GplvmModel &model, const MatrixXd &X, const UncertaintyOptions &o)
{
	std::mt19937_64 rng(o.seed);
	std::vector<MatrixXd> out;
	out.reserve(X.rows());
	for (Eigen::Index n = 0; n < X.rows(); ++n)
		out.push_back(covariance(mappedSamples(model, X.row(n).transpose(), o, rng)));
	return out;
}

std::vector<MatrixXd> augmentedCovariances(const GplvmModel &model, const MatrixXd &X, const UncertaintyOptions &o)
{
	std::mt19937_64 rng(o.seed);
	std::vector<MatrixXd> out;
	out.reserve(X.rows());
	const Eigen::Index q = X.cols();
	MatrixXd prev = mappedSamples(model, X.row(0).transpose(), o, rng);
	for (Eigen::Index n = 0; n < X.rows(); ++n) {
		const MatrixXd cur = n == 0 ? prev : mappedSamples(model, X.row(n).transpose(), o, rng);
		MatrixXd aug(cur.rows(), 2 * q);
		aug.leftCols(q) = cur;
		aug.rightCols(q) = n == 0 ? MatrixXd::Zero(cur.rows(), q) : MatrixXd(cur - prev);
		out.push_back(covariance(aug));
		// Reused as the predecessor of the next pair: within each pair the two
		// draws are still independent.
		prev = cur;
	}
	return out;
}

} // namespace pirouette::learn
