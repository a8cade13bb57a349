// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/baselines.h"

#include <algorithm>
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

// (d) Fig. 3's middle row: annealing over latent points. Every particle's
// joint angles are the GP mean at its latent point, after the diffusion and
// after every resampling (the joints are gathered with the state).
TEST(Baselines, LatentAnnealedFilterTracksOnTheManifold)
{
	SyntheticModel sm;
	AnnealingConfig c;
	c.particles = 100;
	c.layers = 5;
	AnnealedParticleFilter f;
	ASSERT_TRUE(f.init(sm.model, c));
	EXPECT_STREQ(f.name(), "latent-apf");
	EXPECT_TRUE(f.latentSpace());
	EXPECT_EQ(f.poses().jointAngleCount, sm.model.layout.thetaCount);
	// No initial pose: it starts from the prototypes, as ours does.
	const double rms = trackRms(f, sm, 60, 5);
	EXPECT_LT(rms, 0.05); // the truth lies on the synthetic manifold
	EXPECT_EQ(f.counters().resamples, 60u * 5u);
	printf("latent APF rms %.3f rad\n", rms);

	GpMean gp;
	int outputs[19];
	for (int j = 0; j < 19; ++j)
		outputs[j] = j;
	ASSERT_TRUE(gp.init(sm.model.gp, outputs, 19));
	// The particles' latent points are not all one (the annealing keeps a spread).
	const PoseBatch b = f.poses();
	double maxDiff = 0.0, spread = 0.0;
	for (int i = 0; i < b.count; ++i) {
		float y[19];
		const float *a = b.jointAngles + size_t(i) * 19;
		gp.evaluate(f.particleState(i), y);
		for (int j = 0; j < 19; ++j) {
			maxDiff = std::max(maxDiff, double(std::fabs(y[j] - a[j])));
			spread = std::max(spread, double(std::fabs(a[j] - b.jointAngles[j])));
		}
	}
	EXPECT_EQ(maxDiff, 0.0) << "a particle's joint angles are not the GP mean at its latent point";
	EXPECT_GT(spread, 0.0);
}

// The first layer's diffusion along latent dimension d is the scale times
// the RMS per-frame displacement the prototypes expect along d.
TEST(Baselines, LatentAnnealedDiffusionFollowsThePrototypeVelocities)
{
	SyntheticModel sm;
	const PrototypeView &pr = sm.model.prototypes;
	const int q = sm.model.gp.latentDim;
	AnnealingConfig c;
	c.particles = 16;
	c.latentSigmaScale = 2.f;
	AnnealedParticleFilter f;
	ASSERT_TRUE(f.init(sm.model, c));
	for (int d = 0; d < q; ++d) {
		double sum = 0.0;
		for (int k = 0; k < pr.count; ++k) {
			const int r = q + d;
			const double mu = pr.means[size_t(k) * pr.dim + r];
			double var = 0.0;
			for (int col = 0; col < pr.dim; ++col) {
				const double l = pr.chol[(size_t(k) * pr.dim + r) * pr.dim + col];
				var += l * l;
			}
			sum += mu * mu + var;
		}
		const double want = 2.0 * std::sqrt(sum / pr.count);
		EXPECT_NEAR(f.diffusionSigma()[d], want, 1e-5 * want + 1e-9) << "dimension " << d;
	}
	// The synthetic motion moves omega per frame around the unit circle.
	EXPECT_NEAR(f.diffusionSigma()[0], 2.0 * sm.omega / std::sqrt(2.0), 0.3 * sm.omega);
	c.latentSigmaScale = 0.f;
	EXPECT_FALSE(f.init(sm.model, c));
}
