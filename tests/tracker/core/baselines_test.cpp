// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/baselines.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/core/gp_mean.h"

#include "synthetic_model.h"
#include "track_rms.h"

using namespace pirouette::core;
using coretest::SyntheticModel;
using coretest::TargetPoseScorer;
using coretest::trackRms;

TEST(Baselines, FirstOrderModelOfAFirstOrderChainTracksLikeOurs)
{
	SyntheticModel sm;
	FirstOrderModel fomm;
	ASSERT_TRUE(fomm.build(sm.model));
	FilterConfig c;
	c.particles = 150;
	c.weightPower = 2.f;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(fomm.model, c, "latent-fomm"));
	EXPECT_STREQ(pf.name(), "latent-fomm");
	const double rms = trackRms(pf, sm, 120, 20);
	EXPECT_LT(rms, 0.2);
}

TEST(Baselines, PoseSpaceVlmmTracks)
{
	SyntheticModel sm;
	PoseSpaceConfig c;
	c.particles = 200;
	c.weightPower = 2.f;
	c.samplesPerPrototype = 100;
	c.clampToLimits = false; // the synthetic GP ignores the body's limits
	PoseSpaceVlmmFilter f;
	ASSERT_TRUE(f.init(sm.model, c));
	const double rms = trackRms(f, sm, 120, 20);
	EXPECT_TRUE(std::isfinite(rms));
	EXPECT_LT(rms, 0.5);
	printf("pose-space VLMM rms %.3f rad\n", rms);
}

TEST(Baselines, AnnealedFilterTracksFromTheInitialPose)
{
	SyntheticModel sm;
	AnnealingConfig c;
	c.particles = 100;
	c.layers = 5;
	c.clampToLimits = false;
	AnnealedParticleFilter f;
	ASSERT_TRUE(f.init(19, c));
	// Start at the truth's first pose (APF needs an initialisation).
	GpMean gp;
	int outputs[19];
	for (int j = 0; j < 19; ++j)
		outputs[j] = j;
	ASSERT_TRUE(gp.init(sm.model.gp, outputs, 19));
	float x[8];
	sm.truthLatent(0, 0.3f, x);
	Pose p0;
	gp.evaluate(x, p0.jointAngles);
	f.setInitialPose(p0);
	f.reinitialise(RootHint{});
	const double rms = trackRms(f, sm, 60, 5);
	EXPECT_LT(rms, 0.3);
	EXPECT_EQ(f.counters().resamples, 60u * 5u);
	printf("APF rms %.3f rad\n", rms);
}

TEST(Baselines, AnnealedFilterRejectsBadConfig)
{
	AnnealedParticleFilter f;
	AnnealingConfig c;
	c.layers = 0;
	EXPECT_FALSE(f.init(19, c));
	c.layers = 5;
	c.survivalRate = 1.f;
	EXPECT_FALSE(f.init(19, c));
}
