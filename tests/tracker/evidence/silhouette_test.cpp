// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/silhouette.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "synthetic_scene.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;

namespace {

struct Scene {
	common::Rig rig = makeRig(5);
	Renderer renderer{ rig };
};

Scene &scene()
{
	static Scene s;
	return s;
}

double maskIoU(const std::vector<uint8_t> &truth, const uint8_t *mask)
{
	size_t inter = 0, uni = 0;
	for (size_t i = 0; i < truth.size(); i++) {
		inter += truth[i] && mask[i];
		uni += truth[i] || mask[i];
	}
	return uni ? double(inter) / double(uni) : 1.0;
}

// Learns from `learn` empty frames, then returns the mean mask IoU over a few
// subject frames (all cameras).
double runIoU(float noise, float gainDrift, bool shadows, int learn = 10)
{
	Scene &s = scene();
	SilhouetteConfig cfg;
	cfg.learnFrames = learn;
	std::vector<BackgroundModel> bg(s.rig.cameras.size());
	for (BackgroundModel &b : bg)
		EXPECT_TRUE(b.init(320, 240, cfg).isOk());
	std::vector<uint8_t> mask(320 * 240);
	Frame f;
	BoneFrame bones[kBones];
	poseBones(motion(0), bones);
	for (int i = 0; i < learn; i++) {
		RenderOptions o;
		o.subject = false;
		o.noiseSigma = noise;
		o.seed = uint64_t(100 + i);
		s.renderer.render(bones, o, f);
		for (size_t c = 0; c < bg.size(); c++) {
			EXPECT_EQ(bg[c].state(), SilhouetteState::Learning);
			EXPECT_EQ(bg[c].step(f.views()[c], mask.data()), 0);
		}
	}
	double sum = 0;
	int n = 0;
	for (int frame = 0; frame < 3; frame++) {
		poseBones(motion(frame * 7), bones);
		RenderOptions o;
		o.noiseSigma = noise;
		o.shadows = shadows;
		o.gain = 1.f + gainDrift * float(frame + 1) / 3.f;
		o.seed = uint64_t(1000 + frame);
		s.renderer.render(bones, o, f);
		const std::vector<ImageView> views = f.views();
		for (size_t c = 0; c < bg.size(); c++) {
			EXPECT_EQ(bg[c].state(), SilhouetteState::Ready);
			EXPECT_GE(bg[c].step(views[c], mask.data()), 0);
			sum += maskIoU(f.mask[c], mask.data());
			n++;
		}
	}
	return sum / n;
}

} // namespace

TEST(Silhouette, CleanIoU)
{
	const double iou = runIoU(0.f, 0.f, false);
	std::printf("silhouette IoU clean: %.4f\n", iou);
	EXPECT_GT(iou, 0.99);
}

TEST(Silhouette, NoiseAndShadowsIoU)
{
	const double iou = runIoU(4.f, 0.f, true);
	std::printf("silhouette IoU noise 4 + shadows: %.4f\n", iou);
	EXPECT_GT(iou, 0.96);
}

TEST(Silhouette, IlluminationDriftIoU)
{
	// 10 % brighter over the run: brightness distortion keeps it background.
	const double iou = runIoU(3.f, 0.1f, true);
	std::printf("silhouette IoU noise 3 + shadows + 10%% gain drift: %.4f\n", iou);
	EXPECT_GT(iou, 0.96);
}

TEST(Silhouette, RejectsBadConfigAndSize)
{
	BackgroundModel bg;
	SilhouetteConfig cfg;
	cfg.learnFrames = 0;
	EXPECT_FALSE(bg.init(320, 240, cfg).isOk());
	cfg.learnFrames = 1;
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
