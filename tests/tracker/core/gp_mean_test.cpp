// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/gp_mean.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_model.h"

using namespace pirouette::core;

TEST(GpMean, MatchesDirectEquation2)
{
	coretest::SyntheticModel sm(3, 30, 6);
	const GpPredictorView &gp = sm.model.gp;
	const int outputs[4] = { 0, 5, 18, 40 };
	GpMean mean;
	ASSERT_TRUE(mean.init(gp, outputs, 4));
	const float x[3] = { 0.4f, -0.7f, 0.2f };
	float out[4];
	mean.evaluate(x, out);
	for (int o = 0; o < 4; ++o) {
		const int d = outputs[o];
		double acc = 0;
		for (int j = 0; j < gp.pseudoCount; ++j) {
			double d2 = 0;
			for (int c = 0; c < 3; ++c) {
				const double e = x[c] - gp.pseudoInputs[j * 3 + c];
				d2 += e * e;
			}
			const double k = gp.alphaRbf * std::exp(-0.5 * gp.gamma * d2) + gp.alphaBias;
			acc += k * gp.meanWeights[j * gp.featureDim + d];
		}
		const double y = acc * gp.outputScale[d] + gp.outputMean[d];
		EXPECT_NEAR(out[o], y, 1e-5 + 1e-5 * std::fabs(y)) << "output " << d;
	}
}

// var(x) = alphaRbf + alphaBias + 1/beta - k(x, U) V k(U, x), k with the bias.
TEST(GpVariance, MatchesTheDirectQuadraticForm)
{
	coretest::SyntheticModel sm(3, 30, 6);
	GpPredictorView gp = sm.model.gp;
	const int m = gp.pseudoCount;
	// A symmetric V: Kuu^-1 would be the noise-free variance; any symmetric
	// matrix checks the algebra.
	std::vector<float> v(size_t(m) * m);
	for (int i = 0; i < m; ++i)
		for (int j = 0; j <= i; ++j)
			v[size_t(i) * m + j] = v[size_t(j) * m + i] = 0.01f * float((i * 7 + j * 3) % 11) - 0.03f;
	gp.varianceMatrix = v.data();
	gp.beta = 20.f;
	gp.alphaBias = 0.1f;
	GpVariance var;
	ASSERT_TRUE(var.init(gp));
	ASSERT_TRUE(var.available());
	const float x[3] = { 0.4f, -0.7f, 0.2f };
	std::vector<double> k(static_cast<size_t>(m));
	for (int j = 0; j < m; ++j) {
		double d2 = 0;
		for (int c = 0; c < 3; ++c) {
			const double e = x[c] - gp.pseudoInputs[j * 3 + c];
			d2 += e * e;
		}
		k[size_t(j)] = gp.alphaRbf * std::exp(-0.5 * gp.gamma * d2) + gp.alphaBias;
	}
	double quad = 0;
	for (int i = 0; i < m; ++i)
		for (int j = 0; j < m; ++j)
			quad += k[size_t(i)] * v[size_t(i) * m + j] * k[size_t(j)];
	const double want = gp.alphaRbf + gp.alphaBias + 1.0 / gp.beta - quad;
	EXPECT_NEAR(var.evaluate(x), want, 1e-4 * (1 + std::fabs(want)));
	// Far from every pseudo-input only the bias is left in k.
	const float far[3] = { 1e3f, 1e3f, 1e3f };
	double sumV = 0;
	for (float e : v)
		sumV += e;
	EXPECT_NEAR(var.evaluate(far), gp.alphaRbf + gp.alphaBias + 1.0 / gp.beta - 0.01 * sumV, 1e-4);
}

TEST(GpVariance, OffWithoutAVarianceMatrix)
{
	coretest::SyntheticModel sm;
	GpPredictorView gp = sm.model.gp;
	gp.varianceMatrix = nullptr;
	GpVariance var;
	ASSERT_TRUE(var.init(gp));
	EXPECT_FALSE(var.available());
	const float x[3] = {};
	EXPECT_TRUE(std::isnan(var.evaluate(x)));
}

TEST(GpMean, RejectsBadOutputs)
{
	coretest::SyntheticModel sm;
	const int bad[1] = { 41 };
	GpMean mean;
	EXPECT_FALSE(mean.init(sm.model.gp, bad, 1));
}

TEST(LatentModel, ValidateNamesTheProblem)
{
	coretest::SyntheticModel sm;
	EXPECT_TRUE(validate(sm.model));
	LatentModel m = sm.model;
	m.gp.latentDim = 99;
	pirouette::Status s = validate(m);
	EXPECT_FALSE(s);
	EXPECT_NE(std::string(s.message()).find("latent"), std::string::npos);
	m = sm.model;
	m.pfsa.symbols = 3;
	EXPECT_FALSE(validate(m));
	m = sm.model;
	m.prototypes.dim = 3;
	EXPECT_FALSE(validate(m));
}
