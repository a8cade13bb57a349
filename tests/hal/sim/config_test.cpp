// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/config.h"

#include <fstream>

#include <gtest/gtest.h>

using namespace pirouette;
using namespace pirouette::sim;

namespace {
const std::string kFaults = std::string(PIROUETTE_TEST_DATA_DIR) + "/sim/faults_all.yaml";

std::string writeTmp(const char *name, const std::string &text)
{
	const std::string p = testing::TempDir() + "/hal_sim_cfg_" + name;
	std::ofstream(p) << text;
	return p;
}
} // namespace

TEST(SimConfig, ReadsEveryFault)
{
	SimConfig c;
	std::string err;
	ASSERT_TRUE(loadSimConfig(kFaults, 5, c, &err).isOk()) << err;
	EXPECT_EQ(c.seed, 7u);
	EXPECT_DOUBLE_EQ(c.noiseSigma, 2.5);
	EXPECT_DOUBLE_EQ(c.illuminationDrift, 0.05);
	EXPECT_EQ(c.backgroundFrames, 30);
	EXPECT_EQ(c.missedPulses, (std::vector<uint64_t>{ 45, 46 }));
	ASSERT_EQ(c.cameras.size(), 5u);
	for (const auto &cam : c.cameras)
		EXPECT_DOUBLE_EQ(cam.jitterUs, 50.0); // camera_defaults apply to all
	EXPECT_DOUBLE_EQ(c.cameras[0].offsetUs, 120.0);
	ASSERT_EQ(c.cameras[0].exposureJumps.size(), 2u);
	EXPECT_EQ(c.cameras[0].exposureJumps[0].frame, 60u);
	EXPECT_DOUBLE_EQ(c.cameras[0].exposureJumps[0].gain, 1.5);
	EXPECT_EQ(c.cameras[1].dropFrames, (std::vector<uint64_t>{ 35, 36, 37 }));
	EXPECT_DOUBLE_EQ(c.cameras[1].dropProbability, 0.02);
	EXPECT_EQ(c.cameras[2].lateFrames, (std::vector<uint64_t>{ 40, 50 }));
	EXPECT_DOUBLE_EQ(c.cameras[2].lateMs, 45.0);
	EXPECT_EQ(c.cameras[3].dead.from, 52);
	EXPECT_EQ(c.cameras[3].dead.to, 64);
	EXPECT_TRUE(c.cameras[3].dead.contains(52));
	EXPECT_FALSE(c.cameras[3].dead.contains(64));
	EXPECT_DOUBLE_EQ(c.cameras[4].noiseSigma, 4.0);
	EXPECT_EQ(c.cameras[4].noiseBurst.from, 70);
	EXPECT_EQ(c.occluder.active.from, 55);
	EXPECT_EQ(c.occluder.active.to, 85);
	EXPECT_FLOAT_EQ(c.occluder.velocityMmS[0], 400.f);
	EXPECT_EQ(c.occluder.rgb[0], 120);
}

TEST(SimConfig, ErrorsNameFileAndField)
{
	struct Case {
		const char *text, *field;
	};
	const Case cases[] = {
		{ "%YAML:1.0\nnoise_sigmaa: 3\n", "noise_sigmaa" },
		{ "%YAML:1.0\ncameras:\n  - { index: 9, die_at: 3 }\n", "cameras[0].index" },
		{ "%YAML:1.0\ncameras:\n  - { index: 0, die_at: 5, revive_at: 2 }\n", "cameras[0].revive_at" },
		{ "%YAML:1.0\ncameras:\n  - { index: 0, drop_probability: 1.5 }\n", "cameras[0].drop_probability" },
		{ "%YAML:1.0\ncameras:\n  - { index: 0, exposure_jumps: [ 3 ] }\n", "cameras[0].exposure_jumps" },
		{ "%YAML:1.0\ncameras:\n  - { index: 0, drop_frames: [ -2 ] }\n", "cameras[0].drop_frames" },
		{ "%YAML:1.0\ntrigger: { missed: [ 1 ] }\n", "trigger.missed" },
		{ "%YAML:1.0\noccluder: { from: 3, a: [ 1, 2 ] }\n", "occluder.a" },
	};
	int i = 0;
	for (const Case &c : cases) {
		const std::string p = writeTmp(("bad" + std::to_string(i++) + ".yaml").c_str(), c.text);
		SimConfig out;
		std::string err;
		EXPECT_FALSE(loadSimConfig(p, 2, out, &err).isOk()) << c.text;
		EXPECT_NE(err.find(p), std::string::npos) << err;
		EXPECT_NE(err.find(c.field), std::string::npos) << err;
	}
}
