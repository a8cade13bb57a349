// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/gplvm.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

using namespace pirouette::learn;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

MatrixXd randomMatrix(int r, int c, unsigned seed, double scale = 1.0)
{
	std::mt19937 rng(seed);
	std::normal_distribution<double> n(0, scale);
	MatrixXd m(r, c);
	for (int j = 0; j < c; ++j)
		for (int i = 0; i < r; ++i)
			m(i, j) = n(rng);
	return m;
}

// Central differences, relative error per coordinate against the analytic gradient.
void checkGradient(const DtcObjective &obj, const VectorXd &theta)
{
	VectorXd g;
	const double f0 = obj.evaluate(theta, &g);
	ASSERT_TRUE(std::isfinite(f0));
	ASSERT_EQ(g.size(), obj.size());
	for (int i = 0; i < obj.size(); ++i) {
		const double h = 1e-5 * std::max(1.0, std::abs(theta[i]));
		VectorXd tp = theta, tm = theta;
		tp[i] += h;
		tm[i] -= h;
		const double fd = (obj.evaluate(tp, nullptr) - obj.evaluate(tm, nullptr)) / (2 * h);
		EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << i;
	}
}

} // namespace

TEST(Gplvm, SquaredDistances)
{
	const MatrixXd a = randomMatrix(5, 3, 1), b = randomMatrix(4, 3, 2);
	const MatrixXd r = squaredDistances(a, b);
	for (int i = 0; i < 5; ++i)
		for (int j = 0; j < 4; ++j)
			EXPECT_NEAR(r(i, j), (a.row(i) - b.row(j)).squaredNorm(), 1e-12);
}

TEST(Gplvm, DtcEqualsFullGpWhenPseudoInputsAreTheData)
{
	// With U = X, Q = K_nn (up to jitter): the DTC objective equals eq. (1) computed densely.
	const int n = 12, d = 4, q = 2;
	const MatrixXd Y = randomMatrix(n, d, 3);
	const MatrixXd X = randomMatrix(n, q, 4);
	const KernelParams k{ 1.3, 0.7, 0.05, 20.0 };
	const DtcObjective obj(Y, nullptr, q, n, 1e-10);
	const double f = obj.evaluate(obj.pack(X, X, k), nullptr);
	MatrixXd K = (rbf(X, X, k.gamma) * k.alpha).array() + k.bias;
	K.diagonal().array() += 1.0 / k.beta;
	const Eigen::LLT<MatrixXd> L(K);
	const double logdet = 2 * L.matrixLLT().diagonal().array().log().sum();
	const double ref = 0.5 * d * logdet + 0.5 * (Y.transpose() * L.solve(Y)).trace() +
			   0.5 * n * d * std::log(2 * M_PI) + 0.5 * X.squaredNorm();
	EXPECT_NEAR(f, ref, 1e-6 * std::abs(ref));
}

TEST(Gplvm, GradientFreeLatent)
{
	const int n = 15, d = 5, q = 2, m = 6;
	const MatrixXd Y = randomMatrix(n, d, 5);
	const DtcObjective obj(Y, nullptr, q, m);
	const VectorXd theta = obj.pack(randomMatrix(n, q, 6), randomMatrix(m, q, 7), { 1.2, 0.8, 0.1, 15.0 });
	checkGradient(obj, theta);
}

TEST(Gplvm, GradientBackConstrained)
{
	const int n = 14, d = 6, q = 3, m = 5;
	const MatrixXd Y = randomMatrix(n, d, 8);
	const MatrixXd Kbc = rbf(Y, Y, 0.1);
	const DtcObjective obj(Y, &Kbc, q, m);
	const VectorXd theta = obj.pack(randomMatrix(n, q, 9, 0.3), randomMatrix(m, q, 10), { 0.9, 1.5, 0.02, 40.0 });
	checkGradient(obj, theta);
}

TEST(Gplvm, TrainReducesObjectiveAndPredicts)
{
	// A 1-D curve embedded in 6-D plus a little noise (noise-free data drives
	// beta to infinity): a low-dimensional latent space must explain it.
	const int n = 80, d = 6;
	MatrixXd Y = randomMatrix(n, d, 11, 0.01);
	for (int i = 0; i < n; ++i) {
		const double t = 2.0 * M_PI * i / n;
		Y.row(i) += (Eigen::Matrix<double, 1, 6>() << std::sin(t), std::cos(t), std::sin(2 * t),
			     0.5 * std::cos(2 * t), t / 3, 0.1 * std::sin(3 * t))
				    .finished();
	}
	GplvmOptions o;
	o.latentDim = 2;
	o.numInducing = 20;
	o.maxIterations = 200;
	const GplvmModel model = trainGplvm(Y, o);
	ASSERT_GE(model.objectiveTrace.size(), 2u);
	EXPECT_LT(model.objectiveTrace.back(), model.objectiveTrace.front());
	const MatrixXd Yhat = model.predictMean(model.X);
	const double rmse = std::sqrt((Yhat - Y).squaredNorm() / (n * d));
	EXPECT_LT(rmse, 0.03);
	// Back-mapping the training data reproduces the training latent points.
	EXPECT_LT((model.backMap(Y) - model.X).norm(), 1e-6 * std::max(1.0, model.X.norm()));
	// Variance is small at the data and grows far away.
	const VectorXd v = model.predictVariance(model.X);
	const MatrixXd far = MatrixXd::Constant(1, 2, 50.0);
	EXPECT_GT(model.predictVariance(far)[0], 3 * v.mean())
		<< "mean " << v.mean() << " min " << v.minCoeff() << " k " << model.kernel.alpha << " "
		<< model.kernel.gamma << " " << model.kernel.bias << " " << model.kernel.beta << " it "
		<< model.iterations << " " << model.stopReason;
	// The least-squares latent point fits at least as well as the back-mapping.
	const VectorXd y0 = Y.row(7).transpose();
	const VectorXd ys = (y0 - model.outMean).cwiseQuotient(model.outScale);
	const VectorXd xb = model.backMap(Y.row(7)).row(0).transpose();
	const VectorXd xf = model.fitLatent(y0, xb);
	EXPECT_LE(model.latentResidual(ys, xf, nullptr), model.latentResidual(ys, xb, nullptr) + 1e-12);

	// Its gradient against central differences, at the data and away from it.
	for (const VectorXd &x : { xb, VectorXd(xb + VectorXd::Constant(2, 0.7)) }) {
		VectorXd g;
		model.latentResidual(ys, x, &g);
		for (int i = 0; i < 2; ++i) {
			const double h = 1e-4;
			VectorXd xp = x, xm = x;
			xp[i] += h;
			xm[i] -= h;
			const double fd =
				(model.latentResidual(ys, xp, nullptr) - model.latentResidual(ys, xm, nullptr)) /
				(2 * h);
			EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "coordinate " << i;
		}
	}
}
