// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/silhouette.h"

#include <vector>

#include <gtest/gtest.h>

using namespace pirouette::evidence;

// Mask quality is measured on simulated recordings (sim_recording_test.cpp).
TEST(Silhouette, RejectsBadConfigAndSize)
{
	BackgroundModel bg;
	SilhouetteConfig cfg;
	cfg.learnFrames = 0;
	EXPECT_FALSE(bg.init(320, 240, cfg).isOk());
	cfg.learnFrames = 1;
	cfg.deepShadowLow = 0.6f; // above shadowLow
	EXPECT_FALSE(bg.init(320, 240, cfg).isOk());
	cfg.deepShadowLow = 0.1f;
	EXPECT_FALSE(bg.init(0, 240, cfg).isOk());
	EXPECT_FALSE(bg.init(4000, 4000, cfg).isOk());
	ASSERT_TRUE(bg.init(32, 24, cfg).isOk());
	std::vector<uint8_t> img(32 * 24 * 3, 10), mask(32 * 24);
	EXPECT_EQ(bg.step({ img.data(), 16, 24, 48 }, mask.data()), -1);
	EXPECT_EQ(bg.step({ nullptr, 32, 24, 96 }, mask.data()), -1);
	EXPECT_EQ(bg.step({ img.data(), 32, 24, 96 }, mask.data()), 0);
	EXPECT_EQ(bg.state(), SilhouetteState::Ready);
	EXPECT_EQ(bg.step({ img.data(), 32, 24, 96 }, mask.data()), 0);
}
