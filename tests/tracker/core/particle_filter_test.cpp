// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/particle_filter.h"

#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/core/dynamics.h"
#include "pirouette/core/gp_mean.h"

#include "synthetic_model.h"
#include "track_rms.h"

using namespace pirouette::core;
using pirouette::core::coretest::SyntheticModel;
using pirouette::core::coretest::TargetPoseScorer;
using pirouette::core::coretest::trackRms;

TEST(Weights, InverseDivergenceIsThePaperRule)
{
	const float d[3] = { 1.f, 2.f, 4.f };
	float w[3];
	ASSERT_TRUE(divergenceToWeights(d, 3, 1.f, 0.f, w));
	EXPECT_NEAR(w[0] / w[1], 2.0, 1e-5);
	EXPECT_NEAR(w[1] / w[2], 2.0, 1e-5);
	EXPECT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-6);
	ASSERT_TRUE(divergenceToWeights(d, 3, 3.f, 0.f, w));
	EXPECT_NEAR(w[0] / w[1], 8.0, 1e-4);
	const float bad[2] = { NAN, INFINITY };
	EXPECT_FALSE(divergenceToWeights(bad, 2, 1.f, 1e-3f, w));
	EXPECT_FLOAT_EQ(w[0], 0.5f);
}

TEST(ParticleFilter, RejectsTooManyParticles)
{
	SyntheticModel sm;
	LatentParticleFilter pf;
	FilterConfig c;
	c.particles = kMaxParticles + 1;
	EXPECT_FALSE(pf.init(sm.model, c));
	c.particles = 0;
	EXPECT_FALSE(pf.init(sm.model, c));
}

TEST(ParticleFilter, SameSeedIsReproducible)
{
	SyntheticModel sm;
	FilterConfig c;
	c.particles = 64;
	c.seed = 99;
	LatentParticleFilter a, b;
	ASSERT_TRUE(a.init(sm.model, c));
	ASSERT_TRUE(b.init(sm.model, c));
	const double ea = trackRms(a, sm, 30, 0);
	const double eb = trackRms(b, sm, 30, 0);
	EXPECT_EQ(ea, eb);
	EXPECT_EQ(0, std::memcmp(&a.estimate().pose, &b.estimate().pose, sizeof(Pose)));
}

TEST(ParticleFilter, TracksTheSyntheticMotion)
{
	SyntheticModel sm;
	FilterConfig c;
	c.particles = 200;
	c.weightPower = 2.f;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	const double rms = trackRms(pf, sm, 200, 20);
	// Joint angles of the synthetic model vary by ~0.5 rad around the circle.
	EXPECT_LT(rms, 0.15) << "rms " << rms;
	EXPECT_GT(pf.counters().prototypeSwitches, 0u);
	EXPECT_EQ(pf.counters().frames, 200u);
	EXPECT_GT(pf.estimate().confidence, 0.f);
	EXPECT_LE(pf.estimate().confidence, 1.f);
}

TEST(ParticleFilter, VlmmBeatsNoGlobalDynamicsAtFewParticles)
{
	// Same filter with a PFSA that never switches prototype: particles can only
	// diffuse. The learnt dynamics must track better.
	SyntheticModel sm;
	std::vector<float> stayGamma(sm.K * sm.K, 0.f);
	std::vector<int32_t> stayTau(sm.K * sm.K, -1);
	for (int k = 0; k < sm.K; ++k) {
		stayGamma[k * sm.K + k] = 1.f;
		stayTau[k * sm.K + k] = k;
	}
	LatentModel frozen = sm.model;
	frozen.pfsa.gamma = stayGamma.data();
	frozen.pfsa.tau = stayTau.data();
	FilterConfig c;
	c.particles = 50;
	c.weightPower = 2.f;
	double ours = 0, other = 0;
	for (uint64_t seed = 1; seed <= 3; ++seed) {
		c.seed = seed;
		LatentParticleFilter a, b;
		ASSERT_TRUE(a.init(sm.model, c));
		ASSERT_TRUE(b.init(frozen, c));
		ours += trackRms(a, sm, 160, 20);
		other += trackRms(b, sm, 160, 20);
	}
	EXPECT_LT(ours, other) << "vlmm " << ours / 3 << " frozen " << other / 3;
}

TEST(ParticleFilter, PredictedPosesAreDistinctPrototypes)
{
	SyntheticModel sm;
	FilterConfig c;
	c.particles = 300;
	c.predictedPoses = 3;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	ASSERT_TRUE(pf.predict());
	Pose out[kMaxPredictedPoses];
	const int n = pf.predictedPoses(out, kMaxPredictedPoses);
	EXPECT_EQ(n, 3);
	// Distinct prototypes give distinct mean poses.
	EXPECT_NE(out[0].jointAngles[0], out[1].jointAngles[0]);
}

TEST(ParticleFilter, ReinitialiseSpreadsAroundTheHint)
{
	SyntheticModel sm;
	FilterConfig c;
	c.particles = 500;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	RootHint h;
	h.rootPos[0] = 1000.f;
	h.rootPos[1] = 900.f;
	h.rootPos[2] = -500.f;
	h.posSigmaMm = 50.f;
	pf.reinitialise(h);
	EXPECT_EQ(pf.counters().reinitialisations, 1u);
	const PoseBatch b = pf.poses();
	double mean[3] = {};
	for (int i = 0; i < b.count; ++i)
		for (int d = 0; d < 3; ++d)
			mean[d] += b.rootPos[i * 3 + d] / b.count;
	EXPECT_NEAR(mean[0], 1000.0, 10.0);
	EXPECT_NEAR(mean[1], 900.0, 10.0);
	EXPECT_NEAR(mean[2], -500.0, 10.0);
}

TEST(ParticleFilter, ReacquiresAfterALoss)
{
	// Track, then jump the truth half way round the circle (a "loss"); after a
	// reinitialisation from s the filter must find the motion again.
	SyntheticModel sm;
	FilterConfig c;
	c.particles = 300;
	c.weightPower = 2.f;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	trackRms(pf, sm, 40, 0);
	pf.reinitialise(RootHint{});
	const double rms = trackRms(pf, sm, 60, 10, 0.3f + float(M_PI));
	EXPECT_LT(rms, 0.15) << rms;
}

TEST(Quaternion, ExpMapOfSmallAndLargeAngles)
{
	const float v0[3] = { 0.f, 0.f, 0.f };
	float q[4];
	detail::expMapToQuat(v0, q);
	EXPECT_FLOAT_EQ(q[0], 1.f);
	const float v1[3] = { 0.f, float(M_PI) / 2, 0.f };
	detail::expMapToQuat(v1, q);
	EXPECT_NEAR(q[0], std::cos(M_PI / 4), 1e-6);
	EXPECT_NEAR(q[2], std::sin(M_PI / 4), 1e-6);
	const float v2[3] = { 1e-5f, 0.f, 0.f };
	detail::expMapToQuat(v2, q);
	EXPECT_NEAR(q[1], 0.5e-5f, 1e-9);
}
