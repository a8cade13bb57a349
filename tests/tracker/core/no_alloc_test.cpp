// SPDX-License-Identifier: Apache-2.0
// Proves the particle filter's frame never allocates: the tripwire (counting
// operator new / malloc + Eigen's run-time no-malloc guard) is armed after
// init() and 2,000 frames run, long enough that every path of a frame is
// taken (prototype switches, local dynamics, refinement, resampling, the
// lost path's re-initialisation), which the test checks.
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/core/baselines.h"
#include "pirouette/core/particle_filter.h"

#include "synthetic_model.h"

using namespace pirouette::core;
namespace tripwire = pirouette::common::tripwire;

TEST(Tripwire, CatchesAnAllocation)
{
	tripwire::reset();
	{
		tripwire::Scope armed;
		std::vector<int> *v = new std::vector<int>(10);
		delete v;
	}
	EXPECT_GE(tripwire::allocations(), 2u);
	tripwire::reset();
	if (tripwire::mallocHooked()) {
		tripwire::Scope armed;
		void *volatile p = malloc(16);
		free(p);
		EXPECT_EQ(tripwire::allocations(), 1u);
	}
}

namespace {
// frames of predict / predictedPoses / update with the tripwire armed, a
// re-initialisation every reinitEvery frames; returns the failed calls.
int runArmed(PoseTracker &t, int frames, int reinitEvery)
{
	coretest::TargetPoseScorer scorer;
	Pose predicted[kMaxPredictedPoses];
	tripwire::reset();
	int failures = 0;
	tripwire::Scope armed;
	for (int i = 0; i < frames; ++i) {
		scorer.target.jointAngles[0] = 0.3f * float(i % 50) / 50.f;
		failures += !t.predict();
		t.predictedPoses(predicted, kMaxPredictedPoses);
		failures += !t.update(scorer);
		if (i % reinitEvery == reinitEvery - 1)
			t.reinitialise(RootHint{}); // the lost path is on the hot path too
	}
	return failures;
}
} // namespace

TEST(NoAlloc, TwoThousandFramesAfterInit)
{
	constexpr int kFrames = 2000;
	coretest::SyntheticModel sm;
	FilterConfig c;
	c.particles = 100;
	c.predictedPoses = kMaxPredictedPoses;
	c.refine.particles = 8; // the local refinement is on the hot path too
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	EXPECT_EQ(runArmed(pf, kFrames, 500), 0);
	EXPECT_EQ(tripwire::allocations(), 0u) << "last allocation: " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_EQ(pf.counters().frames, uint64_t(kFrames));
	// The rare paths ran while armed.
	EXPECT_EQ(pf.counters().reinitialisations, uint64_t(kFrames / 500));
	EXPECT_GT(pf.counters().prototypeSwitches, 0u);
	EXPECT_GT(pf.counters().resamples, 0u);
}

// The latent-space annealed filter (baselines.h) evaluates the GP mean for
// every particle in every layer; none of it allocates either.
TEST(NoAlloc, LatentAnnealedFramesAfterInit)
{
	constexpr int kFrames = 200;
	coretest::SyntheticModel sm;
	AnnealingConfig c;
	c.particles = 64;
	AnnealedParticleFilter f;
	ASSERT_TRUE(f.init(sm.model, c));
	EXPECT_EQ(runArmed(f, kFrames, 100), 0);
	EXPECT_EQ(tripwire::allocations(), 0u) << "last allocation: " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_EQ(f.counters().reinitialisations, uint64_t(kFrames / 100));
	EXPECT_EQ(f.counters().resamples, uint64_t(kFrames) * uint64_t(c.layers));
}
