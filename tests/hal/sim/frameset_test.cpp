// SPDX-License-Identifier: Apache-2.0
// The simulated rig behind the hardware engineer's frame-set assembler: the
// sim is a drop-in backend, and its faults show up as partial sets.
#include <algorithm>

#include <gtest/gtest.h>

#include "pirouette/frameset/assembler.h"

#include "sim_test_util.h"

using namespace pirouette;
using namespace pirouette::sim;
using namespace pirouette::sim::test;

TEST(SimFrameSet, FaultsBecomePartialSets)
{
	SimWorld world;
	SimConfig cfg;
	cfg.backgroundFrames = 0;
	cfg.noiseSigma = 0;
	cfg.cameras.resize(3);
	cfg.cameras[0].offsetUs = 300;
	cfg.cameras[1].dead = { 4, 7 };
	cfg.cameras[2].lateFrames = { 9 };
	cfg.cameras[2].lateMs = 60;
	cfg.missedPulses = { 12 };
	ASSERT_TRUE(world.init(smallRig(3, 32, 24), cfg, nullptr).isOk());
	startAll(world);
	hal::Camera *cams[3] = { &world.camera(0), &world.camera(1), &world.camera(2) };
	frameset::FrameSetAssembler asm_;
	frameset::FrameSetOptions opt;
	opt.edgeTimeoutNs = 2'000'000'000;
	ASSERT_TRUE(asm_.init(world.trigger(), cams, 3, world.clock(), opt).isOk());
	std::vector<uint64_t> seqs;
	std::vector<uint32_t> masks;
	for (int k = 0; k < 15; ++k) {
		frameset::FrameSet set;
		ASSERT_TRUE(asm_.next(set).isOk());
		seqs.push_back(set.triggerSeq);
		masks.push_back(set.presentMask);
		for (uint32_t i = 0; i < 3; ++i) {
			if (set.has(i)) {
				EXPECT_EQ(set.frames[i].triggerSeq, set.triggerSeq);
			}
		}
		ASSERT_TRUE(asm_.release(set).isOk());
	}
	for (size_t k = 0; k < seqs.size(); ++k) {
		const uint64_t s = seqs[k];
		uint32_t expect = 0b111;
		if (s >= 4 && s < 7)
			expect &= ~0b010u; // camera 1 dead
		if (s == 9)
			expect &= ~0b100u; // camera 2 late past the 50 ms set timeout
		EXPECT_EQ(masks[k], expect) << "seq " << s;
	}
	EXPECT_EQ(std::count(seqs.begin(), seqs.end(), 12u), 0); // missed pulse: no set
	EXPECT_EQ(asm_.stats().triggerGaps, 1u);
	EXPECT_GE(asm_.stats().staleFrames, 1u); // the late frame arrived after its set closed
}
