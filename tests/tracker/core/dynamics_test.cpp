// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/dynamics.h"

#include <cmath>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "synthetic_model.h"

using namespace pirouette::core;

TEST(Pfsa, StepFrequenciesFollowGammaAndTau)
{
	// Q = 3 states, K = 2 symbols; tau/gamma arbitrary but defined.
	const int32_t tau[6] = { 1, 2, 0, 2, 1, 0 };
	const float gamma[6] = { 0.25f, 0.75f, 1.0f, 0.0f, 0.5f, 0.5f };
	const float s[3] = { 1.f, 0.f, 0.f };
	PfsaView p{ 3, 2, tau, gamma, s };
	Rng rng(4);
	int counts[2] = {};
	const int n = 40000;
	for (int i = 0; i < n; ++i) {
		const PfsaStep st = pfsaStep(p, 0, rng);
		ASSERT_FALSE(st.restarted);
		ASSERT_EQ(st.state, tau[st.symbol]);
		counts[st.symbol]++;
	}
	EXPECT_NEAR(counts[1] / double(n), 0.75, 0.01);
	const PfsaStep st = pfsaStep(p, 1, rng);
	EXPECT_EQ(st.symbol, 0);
	EXPECT_EQ(st.state, 0);
}

TEST(Pfsa, UndefinedTransitionRestartsFromS)
{
	const int32_t tau[4] = { -1, -1, 1, 1 };
	const float gamma[4] = { 1.f, 0.f, 0.f, 1.f };
	const float s[2] = { 0.f, 1.f };
	PfsaView p{ 2, 2, tau, gamma, s };
	Rng rng(1);
	const PfsaStep st = pfsaStep(p, 0, rng);
	EXPECT_TRUE(st.restarted);
	EXPECT_EQ(st.symbol, 1);
	EXPECT_EQ(st.state, 1);
}

TEST(Prototype, SamplesHaveThePrototypeMeanAndCovariance)
{
	coretest::SyntheticModel sm;
	const PrototypeView &pv = sm.model.prototypes;
	const int d = pv.dim;
	Rng rng(2);
	const int n = 40000;
	const int k = 3;
	Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
	Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
	std::vector<float> x(d), scratch(d);
	std::vector<Eigen::VectorXd> xs;
	for (int i = 0; i < n; ++i) {
		sampleFromPrototype(pv, k, rng, x.data(), scratch.data());
		Eigen::VectorXd v(d);
		for (int c = 0; c < d; ++c)
			v[c] = x[c];
		mean += v;
		cov += v * v.transpose();
	}
	mean /= n;
	cov = cov / n - mean * mean.transpose();
	Eigen::MatrixXf L = Eigen::Map<const Eigen::MatrixXf>(pv.chol + size_t(k) * d * d, d, d).transpose();
	Eigen::MatrixXd truth = (L * L.transpose()).cast<double>();
	for (int c = 0; c < d; ++c)
		EXPECT_NEAR(mean[c], pv.means[k * d + c], 4 * std::sqrt(truth(c, c) / n) + 1e-6);
	EXPECT_LT((cov - truth).norm(), 0.03 * truth.norm());
}

TEST(LocalDynamics, IncrementsFollowSection54)
{
	coretest::SyntheticModel sm;
	const PrototypeView &pv = sm.model.prototypes;
	const int d = pv.dim, q = d / 2;
	const float lambda = 0.5f;
	Rng rng(3);
	const int n = 40000;
	const int k = 1;
	std::vector<float> scratch(2 * d);
	const float x0[4] = { 0.3f, -0.2f, 0.01f, 0.02f };
	double meanDx[2] = {}, meanDv[2] = {}, varDv[2] = {};
	for (int i = 0; i < n; ++i) {
		float s[4] = { x0[0], x0[1], x0[2], x0[3] };
		localDynamics(pv, k, lambda, rng, s, scratch.data());
		for (int c = 0; c < q; ++c) {
			const double dv = s[q + c] - x0[q + c];
			meanDv[c] += dv;
			varDv[c] += dv * dv;
			// x_t - x_{t-1} - x_dot_t = lambda dx
			meanDx[c] += s[c] - x0[c] - s[q + c];
		}
	}
	const float *L = pv.chol + size_t(k) * d * d;
	for (int c = 0; c < q; ++c) {
		EXPECT_NEAR(meanDv[c] / n, 0.0, 1e-3);
		EXPECT_NEAR(meanDx[c] / n, 0.0, 2e-3);
		double sig2 = 0;
		for (int j = 0; j <= q + c; ++j)
			sig2 += double(L[(q + c) * d + j]) * L[(q + c) * d + j];
		EXPECT_NEAR(varDv[c] / n, lambda * lambda * sig2, 0.05 * lambda * lambda * sig2);
	}
}

TEST(Fomm, FirstOrderChainIsItsOwnFomm)
{
	coretest::SyntheticModel sm;
	const int K = sm.K;
	std::vector<int32_t> tau(K * K);
	std::vector<float> gamma(K * K), s(K);
	ASSERT_TRUE(deriveFirstOrderChain(sm.model.pfsa, tau.data(), gamma.data(), s.data()));
	for (int k = 0; k < K; ++k)
		for (int k2 = 0; k2 < K; ++k2) {
			EXPECT_EQ(tau[k * K + k2], k2);
			EXPECT_NEAR(gamma[k * K + k2], sm.gamma[k * K + k2], 1e-4) << k << "," << k2;
		}
}

TEST(Fomm, SecondOrderDependencyIsAveragedAway)
{
	// Symbols {0,1,2}: after "0 2" comes 0, after "1 2" comes 1 (a second-order
	// dependency). The VLMM states: 0 = "0", 1 = "1", 2 = "0 2", 3 = "1 2".
	// Sequences alternate 0 2 0 2 ... or 1 2 1 2 ... each half the time.
	const int32_t tau[12] = { -1, -1, 2, -1, -1, 3, 0, -1, -1, -1, 1, -1 };
	const float gamma[12] = { 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 1, 0 };
	const float s[4] = { 0.5f, 0.5f, 0.f, 0.f };
	PfsaView v{ 4, 3, tau, gamma, s };
	std::vector<int32_t> t(9);
	std::vector<float> g(9), init(3);
	ASSERT_TRUE(deriveFirstOrderChain(v, t.data(), g.data(), init.data()));
	EXPECT_NEAR(g[2 * 3 + 0], 0.5f, 1e-3); // P(0 | 2)
	EXPECT_NEAR(g[2 * 3 + 1], 0.5f, 1e-3); // P(1 | 2)
	EXPECT_NEAR(g[0 * 3 + 2], 1.f, 1e-3);  // P(2 | 0)
}
