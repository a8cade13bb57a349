// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/evidence.h"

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
	AppearanceModel model;
	Scene() { EXPECT_TRUE(model.init(makeShapes(renderer.parts()), kBones).isOk()); }
};

Scene &scene()
{
	static Scene s;
	return s;
}

struct Measured {
	double maskIoU = 0, voxelIoU = 0, centreMean = 0, centreMax = 0;
	int tracking = 0, frames = 0;
};

// Runs the whole stage: `learn` empty frames, then `frames` subject frames,
// candidates = the previous frame's true pose (as the last tracked pose).
Measured run(float noise, bool shadows, int deadCamera, int frames = 3)
{
	Scene &s = scene();
	EvidenceConfig cfg;
	cfg.silhouette.learnFrames = 8;
	EvidenceStage stage;
	EXPECT_TRUE(stage.init(s.rig, s.model.blobCount(), cfg).isOk());
	EvidenceOutput out;
	Frame f;
	BoneFrame bones[kBones];
	for (int i = 0; i < cfg.silhouette.learnFrames; i++) {
		RenderOptions o;
		o.subject = false;
		o.noiseSigma = noise;
		o.seed = uint64_t(50 + i);
		s.renderer.render(bones, o, f);
		const std::vector<ImageView> views = f.views();
		EXPECT_TRUE(stage.step(views, {}, out).isOk());
		EXPECT_EQ(out.state, EvidenceState::Learning);
		EXPECT_EQ(out.learnedFrames, i + 1);
	}
	Measured m;
	const float finest = cfg.voxels.finestMm;
	const int nx = int(2800 / finest) + 1, ny = int(2200 / finest) + 1, nz = nx;
	for (int k = 0; k < frames; k++) {
		const int frame = 4 + 6 * k;
		poseBones(motion(frame), bones);
		RenderOptions o;
		o.noiseSigma = noise;
		o.shadows = shadows;
		o.seed = uint64_t(500 + k);
		s.renderer.render(bones, o, f);
		std::vector<ImageView> views = f.views();
		if (deadCamera >= 0)
			views[size_t(deadCamera)].data = nullptr;
		BoneFrame last[kBones];
		poseBones(motion(frame - 1), last);
		BlobMixture cand;
		s.model.generate(last, cand);
		EXPECT_TRUE(stage.step(views, { &cand, 1 }, out).isOk());
		m.tracking += out.state == EvidenceState::Tracking;
		m.frames++;
		if (deadCamera >= 0) {
			EXPECT_EQ(out.missingCameras, 1u << deadCamera);
		}
		// Silhouette IoU over the live cameras.
		double iouSum = 0;
		int n = 0;
		for (int c = 0; c < stage.cameraCount(); c++) {
			if (c == deadCamera)
				continue;
			size_t inter = 0, uni = 0;
			const uint8_t *mask = stage.mask(c);
			for (size_t i = 0; i < f.mask[size_t(c)].size(); i++) {
				inter += f.mask[size_t(c)][i] && mask[i];
				uni += f.mask[size_t(c)][i] || mask[i];
			}
			iouSum += double(inter) / double(uni);
			n++;
		}
		m.maskIoU += iouSum / n / frames;
		const std::vector<uint8_t> truth =
			s.renderer.trueOccupancy(bones, stage.voxels().originMm, finest, nx, ny, nz);
		m.voxelIoU += iou(truth, rasterise(stage.voxels(), nx, ny, nz)) / frames;
		BlobMixture t;
		s.model.generate(bones, t);
		double mean = 0;
		for (int i = 0; i < t.count; i++) {
			const double d = (out.fit.mixture.mean[size_t(i)] - t.mean[size_t(i)]).norm();
			mean += d / t.count;
			m.centreMax = std::max(m.centreMax, d);
		}
		m.centreMean += mean / frames;
	}
	std::printf("noise %.0f shadows %d dead %d: mask IoU %.3f, voxel IoU %.3f, blob centres mean %.1f mm max %.1f mm, tracking %d/%d\n",
		    noise, int(shadows), deadCamera, m.maskIoU, m.voxelIoU, m.centreMean, m.centreMax, m.tracking,
		    m.frames);
	return m;
}

} // namespace

TEST(EvidenceStage, Clean)
{
	const Measured m = run(0.f, false, -1);
	EXPECT_GT(m.maskIoU, 0.97);
	EXPECT_GT(m.voxelIoU, 0.75);
	EXPECT_LT(m.centreMean, 20.0);
	EXPECT_EQ(m.tracking, m.frames);
}

TEST(EvidenceStage, NoiseAndShadows)
{
	const Measured m = run(4.f, true, -1);
	EXPECT_GT(m.maskIoU, 0.95);
	EXPECT_GT(m.voxelIoU, 0.65);
	EXPECT_LT(m.centreMean, 25.0);
	EXPECT_EQ(m.tracking, m.frames);
}

TEST(EvidenceStage, NoiseShadowsAndDeadCamera)
{
	const Measured m = run(4.f, true, 2);
	EXPECT_GT(m.maskIoU, 0.95);
	EXPECT_GT(m.voxelIoU, 0.6);
	EXPECT_LT(m.centreMean, 30.0);
	EXPECT_EQ(m.tracking, m.frames);
}

TEST(EvidenceStage, FailedCameraAndNoData)
{
	Scene &s = scene();
	EvidenceConfig cfg;
	cfg.silhouette.learnFrames = 2;
	EvidenceStage stage;
	ASSERT_TRUE(stage.init(s.rig, s.model.blobCount(), cfg).isOk());
	Frame f;
	BoneFrame bones[kBones];
	poseBones(motion(0), bones);
	RenderOptions o;
	o.subject = false;
	s.renderer.render(bones, o, f);
	EvidenceOutput out;
	std::vector<ImageView> views = f.views();
	for (int i = 0; i < 2; i++)
		ASSERT_TRUE(stage.step(views, {}, out).isOk());
	// Camera 1 over-exposed (all white): its silhouette is implausible.
	std::vector<uint8_t> white(320 * 240 * 3, 255);
	o.subject = true;
	s.renderer.render(bones, o, f);
	views = f.views();
	views[1].data = white.data();
	BlobMixture cand;
	s.model.generate(bones, cand);
	ASSERT_TRUE(stage.step(views, { &cand, 1 }, out).isOk());
	EXPECT_EQ(out.failedCameras, 2u);
	EXPECT_EQ(out.camerasUsed, 4);
	EXPECT_EQ(out.state, EvidenceState::Tracking);
	// Only one camera left: no data.
	for (int c = 1; c < 5; c++)
		views[size_t(c)].data = nullptr;
	ASSERT_TRUE(stage.step(views, { &cand, 1 }, out).isOk());
	EXPECT_EQ(out.state, EvidenceState::NoData);
}
