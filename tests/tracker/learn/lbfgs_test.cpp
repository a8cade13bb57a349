// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/lbfgs.h"

#include <cmath>

#include <gtest/gtest.h>

using namespace pirouette::learn;

TEST(Lbfgs, Rosenbrock)
{
	auto f = [](const Eigen::VectorXd &x, Eigen::VectorXd &g) {
		double v = 0;
		g.setZero();
		for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
			const double a = x[i + 1] - x[i] * x[i], b = 1 - x[i];
			v += 100 * a * a + b * b;
			g[i] += -400 * a * x[i] - 2 * b;
			g[i + 1] += 200 * a;
		}
		return v;
	};
	Eigen::VectorXd x = Eigen::VectorXd::Constant(10, -1.2);
	LbfgsOptions o;
	o.gradTolerance = 1e-9;
	o.relTolerance = 0;
	const LbfgsResult r = minimizeLbfgs(f, x, o);
	EXPECT_LT(r.f, 1e-12) << r.stopReason;
	EXPECT_LT((x - Eigen::VectorXd::Ones(10)).norm(), 1e-5);
}

TEST(Lbfgs, QuadraticAndNonFiniteRegion)
{
	// f is +inf for x0 > 2: the line search must back off, not fail.
	auto f = [](const Eigen::VectorXd &x, Eigen::VectorXd &g) {
		if (x[0] > 2)
			return std::numeric_limits<double>::infinity();
		g = 2 * (x - Eigen::Vector2d(1.5, -3));
		return (x - Eigen::Vector2d(1.5, -3)).squaredNorm();
	};
	Eigen::VectorXd x = Eigen::Vector2d(-20, 10);
	const LbfgsResult r = minimizeLbfgs(f, x);
	EXPECT_NEAR(x[0], 1.5, 1e-6) << r.stopReason;
	EXPECT_NEAR(x[1], -3, 1e-6);
}

TEST(Lbfgs, NonFiniteStartIsReported)
{
	auto f = [](const Eigen::VectorXd &, Eigen::VectorXd &) {
		return std::nan("");
	};
	Eigen::VectorXd x = Eigen::Vector2d(0, 0);
	const LbfgsResult r = minimizeLbfgs(f, x);
	EXPECT_TRUE(std::isnan(r.f));
	EXPECT_FALSE(r.stopReason.empty());
}

TEST(Lbfgs, FailedLineSearchRestartsAndEndsOnADocumentedRule)
{
	// An ill-scaled quadratic whose gradient carries a relative error of
	// 30 % in a direction that rotates with x: the quasi-Newton model goes
	// wrong, line searches fail, and each failure must restart the memory
	// from the best point (never end the run by itself). f never increases.
	auto f = [](const Eigen::VectorXd &x, Eigen::VectorXd &g) {
		double v = 0;
		for (Eigen::Index i = 0; i < x.size(); ++i) {
			const double s = std::pow(10.0, static_cast<double>(i) / 2);
			v += s * x[i] * x[i];
			g[i] = 2 * s * x[i] * (1 + 0.3 * std::sin(37 * x[(i + 1) % x.size()]));
		}
		return v;
	};
	Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(8, -3, 3);
	LbfgsOptions o;
	o.gradTolerance = 0;
	o.relTolerance = 0;
	o.maxIterations = 2000;
	std::vector<double> trace;
	const LbfgsResult r = minimizeLbfgs(f, x, o, [&](int, double v, const Eigen::VectorXd &) {
		trace.push_back(v);
		return true;
	});
	EXPECT_GT(r.restarts, 0);
	EXPECT_TRUE(r.stopReason == "no decrease along steepest descent" || r.stopReason == "max iterations" ||
		    r.stopReason == "max evaluations")
		<< r.stopReason;
	for (size_t i = 1; i < trace.size(); ++i)
		EXPECT_LE(trace[i], trace[i - 1]);
	EXPECT_LT(r.f, 1e-6) << r.stopReason << " after " << r.iterations;
	Eigen::VectorXd g(x.size());
	EXPECT_DOUBLE_EQ(f(x, g), r.f);
	EXPECT_DOUBLE_EQ(g.lpNorm<Eigen::Infinity>(), r.gradInfNorm);
}
