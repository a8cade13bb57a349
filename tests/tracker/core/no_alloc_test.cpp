// SPDX-License-Identifier: Apache-2.0
// Proves the particle filter's frame never allocates: the tripwire (counting
// operator new / malloc + Eigen's run-time no-malloc guard) is armed after
// init() and 2,000 frames run, long enough that every path of a frame is
// taken (prototype switches, local dynamics, refinement, resampling, the
// lost path's re-initialisation), which the test checks.
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/common/testing/alloc_tripwire.h"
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
	coretest::TargetPoseScorer scorer;
	Pose predicted[kMaxPredictedPoses];
	tripwire::reset();
	int failures = 0;
	{
		tripwire::Scope armed;
		for (int t = 0; t < kFrames; ++t) {
			scorer.target.jointAngles[0] = 0.3f * float(t % 50) / 50.f;
			failures += !pf.predict();
			pf.predictedPoses(predicted, kMaxPredictedPoses);
			failures += !pf.update(scorer);
			if (t % 500 == 499)
				pf.reinitialise(RootHint{}); // the lost path is on the hot path too
		}
	}
	EXPECT_EQ(failures, 0);
	EXPECT_EQ(tripwire::allocations(), 0u) << "last allocation: " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_EQ(pf.counters().frames, uint64_t(kFrames));
	// The rare paths ran while armed.
	EXPECT_EQ(pf.counters().reinitialisations, uint64_t(kFrames / 500));
	EXPECT_GT(pf.counters().prototypeSwitches, 0u);
	EXPECT_GT(pf.counters().resamples, 0u);
}
