// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/gp_mean.h"

#include <cmath>
#include <string>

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
