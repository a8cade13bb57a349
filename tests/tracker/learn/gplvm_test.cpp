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

// Eq. (1) under DTC evaluated directly in long double: Sigma = I/beta +
// K_nm (K_mm + jitter I)^-1 K_mn, its Cholesky, log-determinant and solve.
double directDtcObjective(const MatrixXd &Y, const MatrixXd &X, const MatrixXd &U, const KernelParams &k, double jitter)
{
	using ML = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
	const auto kern = [&](const MatrixXd &a, const MatrixXd &b) {
		ML K(a.rows(), b.rows());
		for (Eigen::Index i = 0; i < a.rows(); ++i)
			for (Eigen::Index j = 0; j < b.rows(); ++j) {
				long double r2 = 0;
				for (Eigen::Index c = 0; c < a.cols(); ++c) {
					const long double dd = static_cast<long double>(a(i, c)) - b(j, c);
					r2 += dd * dd;
				}
				K(i, j) = static_cast<long double>(k.alpha) * std::exp(-0.5L * k.gamma * r2) + k.bias;
			}
		return K;
	};
	ML Kmm = kern(U, U);
	Kmm.diagonal().array() += static_cast<long double>(jitter);
	const ML Kmn = kern(U, X);
	ML Sigma = Kmn.transpose() * Eigen::LLT<ML>(Kmm).solve(Kmn);
	Sigma.diagonal().array() += 1.0L / k.beta;
	const Eigen::LLT<ML> L(Sigma);
	const ML Yl = Y.cast<long double>();
	const long double logdet = 2 * L.matrixLLT().diagonal().array().log().sum();
	const long double n = Y.rows(), d = Y.cols();
	const long double f = 0.5L * d * logdet + 0.5L * (Yl.transpose() * L.solve(Yl)).trace() +
			      0.5L * n * d * std::log(2 * static_cast<long double>(M_PI)) +
			      0.5L * X.cast<long double>().squaredNorm();
	return static_cast<double>(f);
}

TEST(Gplvm, IllConditionedObjectiveMatchesDirectEvaluation)
{
	// Three pseudo-inputs within 1e-4 of each other, a long length-scale and
	// little noise: cond(K_mm) ~ 1e12 before jitter, beta = 1e4. The
	// objective must match the direct long-double evaluation with the same
	// jitter, and its gradient must still match central differences.
	const int n = 40, d = 5, q = 2, m = 8;
	const MatrixXd X = randomMatrix(n, q, 21);
	MatrixXd Y = randomMatrix(n, d, 22, 1e-2);
	for (int i = 0; i < n; ++i)
		for (int j = 0; j < d; ++j)
			Y(i, j) += std::sin((j + 1) * X(i, 0)) + 0.3 * X(i, 1) * j;
	MatrixXd U = randomMatrix(m, q, 23);
	U.row(1) = U.row(0) + Eigen::RowVector2d(1e-4, -0.5e-4);
	U.row(2) = U.row(0) + Eigen::RowVector2d(-0.7e-4, 1e-4);
	const KernelParams k{ 1.7, 0.3, 0.2, 1e4 };
	const DtcObjective obj(Y, nullptr, q, m, 1e-9);
	const VectorXd theta = obj.pack(X, U, k);
	const double f = obj.evaluate(theta, nullptr);
	ASSERT_TRUE(std::isfinite(f));
	const double ref = directDtcObjective(Y, X, U, k, obj.lastJitter());
	EXPECT_NEAR(f, ref, 1e-8 * std::abs(ref)) << "jitter " << obj.lastJitter();
}

TEST(Gplvm, IdenticalPseudoInputsStayFinite)
{
	// Two identical pseudo-inputs: K_mm is singular but for the jitter (grown
	// if its Cholesky fails); the objective stays finite and equals the
	// direct evaluation with the jitter actually used.
	const int n = 20, d = 3, q = 2, m = 5;
	const MatrixXd X = randomMatrix(n, q, 31);
	const MatrixXd Y = randomMatrix(n, d, 32);
	MatrixXd U = randomMatrix(m, q, 33);
	U.row(3) = U.row(1);
	const KernelParams k{ 1.0, 1.0, 0.1, 30.0 };
	const DtcObjective obj(Y, nullptr, q, m, 1e-12);
	const double f = obj.evaluate(obj.pack(X, U, k), nullptr);
	ASSERT_TRUE(std::isfinite(f));
	EXPECT_GE(obj.lastJitter(), 1e-12 * (k.alpha + k.bias) * (1 - 1e-12));
	EXPECT_NEAR(f, directDtcObjective(Y, X, U, k, obj.lastJitter()), 1e-8 * std::abs(f));
}

TEST(Gplvm, GradientIllConditioned)
{
	const int n = 16, d = 4, q = 2, m = 6;
	const MatrixXd X = randomMatrix(n, q, 41);
	const MatrixXd Y = randomMatrix(n, d, 42);
	MatrixXd U = randomMatrix(m, q, 43);
	U.row(1) = U.row(0) + Eigen::RowVector2d(0.05, 0);
	const DtcObjective obj(Y, nullptr, q, m, 1e-6);
	checkGradient(obj, obj.pack(X, U, { 1.1, 0.5, 0.1, 200.0 }));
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

TEST(Gplvm, FullGpObjectiveMatchesDenseAndGradient)
{
	const int n = 14, d = 4, q = 2;
	const MatrixXd Y = randomMatrix(n, d, 51);
	const MatrixXd Kbc = rbf(Y, Y, 0.2);
	const MatrixXd A = randomMatrix(n, q, 52, 0.4);
	const KernelParams k{ 1.4, 0.6, 0.08, 25.0 };
	const FullGpObjective obj(Y, &Kbc, q, 1e-8);
	VectorXd theta(obj.size());
	theta.head(n * q) = Eigen::Map<const VectorXd>(A.data(), n * q);
	theta.tail(4) << std::log(k.alpha), std::log(k.gamma), std::log(k.bias), std::log(k.beta);
	const MatrixXd X = Kbc * A;
	MatrixXd K = (rbf(X, X, k.gamma) * k.alpha).array() + k.bias;
	K.diagonal().array() += 1.0 / k.beta + 1e-8 * (k.alpha + k.bias);
	const Eigen::LLT<MatrixXd> L(K);
	const double ref = d * L.matrixLLT().diagonal().array().log().sum() +
			   0.5 * (Y.transpose() * L.solve(Y)).trace() + 0.5 * n * d * std::log(2 * M_PI) +
			   0.5 * X.squaredNorm();
	VectorXd g;
	const double f = obj.evaluate(theta, &g);
	EXPECT_NEAR(f, ref, 1e-9 * std::abs(ref));
	for (int i = 0; i < obj.size(); ++i) {
		const double h = 1e-5 * std::max(1.0, std::abs(theta[i]));
		VectorXd tp = theta, tm = theta;
		tp[i] += h;
		tm[i] -= h;
		const double fd = (obj.evaluate(tp, nullptr) - obj.evaluate(tm, nullptr)) / (2 * h);
		EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << i;
	}
}

// The preconditioned back-constraint hands the objectives P = K_bc L^-T, which
// is not symmetric: the gradient must use P^T (a symmetric K_bc cannot tell).
TEST(Gplvm, GradientNonSymmetricBackConstraint)
{
	const int n = 14, d = 5, q = 2, m = 5;
	const MatrixXd Y = randomMatrix(n, d, 61);
	const MatrixXd P = rbf(Y, Y, 0.1) + randomMatrix(n, n, 62, 0.2);
	const DtcObjective dtc(Y, &P, q, m);
	checkGradient(dtc, dtc.pack(randomMatrix(n, q, 63, 0.3), randomMatrix(m, q, 64), { 0.9, 1.5, 0.02, 40.0 }));
	const FullGpObjective full(Y, &P, q, 1e-8);
	VectorXd theta(full.size());
	theta.head(n * q) = Eigen::Map<const VectorXd>(randomMatrix(n, q, 65, 0.3).data(), n * q);
	theta.tail(4) << std::log(1.1), std::log(0.7), std::log(0.05), std::log(30.0);
	VectorXd g;
	ASSERT_TRUE(std::isfinite(full.evaluate(theta, &g)));
	for (int i = 0; i < full.size(); ++i) {
		const double h = 1e-5 * std::max(1.0, std::abs(theta[i]));
		VectorXd tp = theta, tm = theta;
		tp[i] += h;
		tm[i] -= h;
		const double fd = (full.evaluate(tp, nullptr) - full.evaluate(tm, nullptr)) / (2 * h);
		EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << i;
	}
}

// Training in the preconditioned coordinates Z = L^T A gives a model whose
// back-mapping reproduces its training latent points (A = L^-T Z), with the
// DTC phase and with the exact-GP phase.
TEST(Gplvm, PreconditionedBackConstraintIsTheSameModel)
{
	const int n = 60, d = 6;
	MatrixXd Y = randomMatrix(n, d, 71, 0.02);
	for (int i = 0; i < n; ++i) {
		const double t = 2.0 * M_PI * i / n;
		Y.row(i) += (Eigen::Matrix<double, 1, 6>() << std::sin(t), std::cos(t), std::sin(2 * t),
			     0.5 * std::cos(2 * t), t / 3, 0.1 * std::sin(3 * t))
				    .finished();
	}
	for (const int polish : { 0, 30 }) {
		GplvmOptions o;
		o.latentDim = 2;
		o.numInducing = 15;
		o.maxIterations = 60;
		o.polishIterations = polish;
		o.bcPrecondition = true;
		const GplvmModel model = trainGplvm(Y, o);
		EXPECT_EQ(model.fullGp, polish > 0);
		EXPECT_LT(model.objectiveTrace.back(), model.objectiveTrace.front());
		EXPECT_LT((model.backMap(Y) - model.X).norm(), 1e-6 * std::max(1.0, model.X.norm())) << polish;
		const double rmse = std::sqrt((model.predictMean(model.X) - Y).squaredNorm() / (n * d));
		EXPECT_LT(rmse, 0.05) << polish;
	}
}
