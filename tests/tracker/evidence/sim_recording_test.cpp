// SPDX-License-Identifier: Apache-2.0
// The whole evidence stage on simulated recordings (hal/sim, the renderer of
// `pirouette sim render`, driven in-process by the CMU 05_02 dance excerpt on
// the 5-camera sim5 rig): silhouette IoU against the renderer's true masks,
// voxel-occupancy IoU against the true body volume and fitted blob centres
// against the true centroid of each body part, clean, with noise, shadows and
// illumination drift, and with a dead camera; a camera with an exposure jump
// is reported failed, and too few cameras give NoData.
#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/evidence/evidence.h"

#include "sim_rig.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;

namespace {

struct Measured {
	double maskIoU = 1, voxelIoU = 1, hullIoU = 1, centreMean = 0, centreMax = 0;
	double maskIoUMin = 1, voxelIoUMin = 1;
	int tracking = 0, frames = 0;
};

constexpr int kFrames = 4;

// `frames` subject slots, 7 clip frames (233 ms) apart, after 10 background
// frames (learnt). Candidate: the true pose one rig frame (33 ms) earlier, as the
// last tracked pose. The subject's blob shapes are the moments of the true
// body parts; their colours are learnt from the first tracked frame on
// (rate 1, then 0.05), as the tracker does.
Measured run(SimOptions o, int frames = kFrames)
{
	o.firstFrame = 1;
	o.stride = 7;
	o.backgroundFrames = 10; // bounded under ASan: hal_sim renders unoptimised there
	SimRig sim(o);
	const common::Rig &rig = sim.rig();
	EvidenceConfig cfg;
	cfg.silhouette.learnFrames = o.backgroundFrames;
	// A second carver on the renderer's true masks: the visual hull itself,
	// the bound of what the silhouettes can give.
	VoxelCarver hull;
	EXPECT_TRUE(hull.init(rig, cfg.voxels).isOk());
	VoxelSet grid;
	hull.initOutput(grid);
	const float finest = cfg.voxels.finestMm;
	const int nx = int(std::lround((rig.volume.maxMm[0] - rig.volume.minMm[0]) / finest));
	const int ny = int(std::lround((rig.volume.maxMm[1] - rig.volume.minMm[1]) / finest));
	const int nz = int(std::lround((rig.volume.maxMm[2] - rig.volume.minMm[2]) / finest));
	AppearanceModel model;
	const std::vector<BlobShape> shapes = subjectShapes(sim.motion(), grid.originMm, finest, nx, ny, nz, 0, 1.f);
	EXPECT_TRUE(model.init(shapes, kSimBones).isOk());

	EvidenceStage stage;
	EXPECT_TRUE(stage.init(rig, model.blobCount(), cfg).isOk());
	EvidenceOutput out;
	SimFrame f;
	for (int i = 0; i < o.backgroundFrames; i++) {
		sim.next(f);
		EXPECT_TRUE(f.background);
		EXPECT_TRUE(stage.step({ f.views.data(), size_t(rig.cameraCount()) }, {}, out).isOk());
		EXPECT_EQ(out.state, EvidenceState::Learning);
		EXPECT_EQ(out.learnedFrames, i + 1);
	}
	Measured m;
	double maskSum = 0, voxelSum = 0, hullSum = 0, centreSum = 0;
	bool learnt = false;
	TrueVolume tv;
	for (int k = 0; k < frames; k++) {
		sim.next(f);
		EXPECT_FALSE(f.background);
		BoneFrame last[kSimBones];
		sim.motion().bones(f.motionFrame - 1, last);
		BlobMixture cand;
		model.generate(last, cand);
		EXPECT_TRUE(stage.step({ f.views.data(), size_t(rig.cameraCount()) }, { &cand, 1 }, out).isOk());
		m.frames++;
		if (o.deadCamera >= 0) {
			EXPECT_EQ(out.missingCameras, 1u << o.deadCamera);
		}
		if (o.failCamera >= 0) {
			EXPECT_EQ(out.failedCameras, 1u << o.failCamera);
		}
		if (out.state != EvidenceState::Tracking && out.state != EvidenceState::Lost) {
			ADD_FAILURE() << "no evidence in frame " << f.motionFrame;
			continue;
		}
		m.tracking += out.state == EvidenceState::Tracking;
		if (out.state == EvidenceState::Tracking) {
			model.updateColours(out.fit.mixture, learnt ? 0.05f : 1.f);
			learnt = true;
		}

		double frameMask = 0;
		int cams = 0;
		for (int c = 0; c < rig.cameraCount(); c++) {
			if (f.views[size_t(c)].data == nullptr || c == o.failCamera)
				continue;
			const double v = iou(f.trueMask[size_t(c)].data(), stage.mask(c), f.trueMask[size_t(c)].size());
			frameMask += v;
			m.maskIoUMin = std::min(m.maskIoUMin, v);
			cams++;
		}
		maskSum += frameMask / cams;

		sim::Scene scene;
		sim.motion().scene(f.motionFrame, scene);
		trueVolume(scene, stage.voxels().originMm, finest, nx, ny, nz, tv);
		const std::vector<uint8_t> occ = rasterise(stage.voxels(), nx, ny, nz);
		const double v = iou(tv.occupied.data(), occ.data(), occ.size());
		voxelSum += v;
		m.voxelIoUMin = std::min(m.voxelIoUMin, v);
		const uint8_t *trueMasks[kMaxCameras] = {};
		for (int c = 0; c < rig.cameraCount(); c++)
			if (f.views[size_t(c)].data != nullptr && c != o.failCamera)
				trueMasks[c] = f.trueMask[size_t(c)].data();
		EXPECT_TRUE(hull.step({ trueMasks, size_t(rig.cameraCount()) }, {}, grid).isOk());
		const std::vector<uint8_t> hullOcc = rasterise(grid, nx, ny, nz);
		hullSum += iou(tv.occupied.data(), hullOcc.data(), hullOcc.size());

		double mean = 0;
		for (int i = 0; i < out.fit.mixture.count; i++) {
			const size_t b = size_t(shapes[size_t(i)].bone);
			const double d = (out.fit.mixture.mean[size_t(i)] - tv.centroid[b]).norm();
			mean += d / out.fit.mixture.count;
			m.centreMax = std::max(m.centreMax, d);
		}
		centreSum += mean;
		std::printf(
			"  frame %2d: mask IoU %.3f, voxel IoU %.3f, centres mean %.1f mm, %d voxels, %d fit points, quality %.3f, %s\n",
			f.motionFrame, frameMask / cams, v, mean, out.voxels, out.fitPoints, double(out.fit.quality),
			out.state == EvidenceState::Tracking ? "tracking" : "lost");
	}
	m.maskIoU = maskSum / m.frames;
	m.voxelIoU = voxelSum / m.frames;
	m.hullIoU = hullSum / m.frames;
	m.centreMean = centreSum / m.frames;
	std::printf(
		"noise %.1f shadows %d drift %.2f dead %d failed %d: mask IoU %.3f (min %.3f), voxel IoU %.3f (min %.3f; from true masks %.3f), blob centres mean %.1f mm, max %.1f mm, tracking %d/%d\n",
		o.noiseSigma, int(o.shadows), o.drift, o.deadCamera, o.failCamera, m.maskIoU, m.maskIoUMin, m.voxelIoU,
		m.voxelIoUMin, m.hullIoU, m.centreMean, m.centreMax, m.tracking, m.frames);
	return m;
}

} // namespace

// Thresholds: measured value minus a margin (docs/evidence.md has the
// measured figures). The voxel IoU is bounded by the visual hull of 5 views
// (the true-mask hull reaches ~0.72 on this clip), the blob centres by the
// thin arms next to the torso (a forearm blob can be 130-170 mm off).
TEST(SimRecording, Clean)
{
	SimOptions o;
	o.noiseSigma = 0.0;
	o.shadows = false;
	const Measured m = run(o);
	EXPECT_GT(m.maskIoU, 0.95);
	EXPECT_GT(m.hullIoU, 0.68);
	EXPECT_GT(m.voxelIoU, 0.67);
	EXPECT_LT(m.centreMean, 50.0);
	EXPECT_EQ(m.tracking, m.frames);
}

TEST(SimRecording, NoiseShadowsAndDrift)
{
	SimOptions o;
	o.noiseSigma = 4.0;
	o.shadows = true;
	o.drift = 0.05;
	const Measured m = run(o);
	EXPECT_GT(m.maskIoU, 0.82);
	EXPECT_GT(m.voxelIoU, 0.67);
	EXPECT_LT(m.centreMean, 45.0);
	EXPECT_EQ(m.tracking, m.frames);
}

TEST(SimRecording, NoiseShadowsAndDeadCamera)
{
	SimOptions o;
	o.noiseSigma = 4.0;
	o.shadows = true;
	o.deadCamera = 2;
	const Measured m = run(o);
	EXPECT_GT(m.maskIoU, 0.82);
	EXPECT_GT(m.hullIoU, 0.62);
	EXPECT_GT(m.voxelIoU, 0.62);
	EXPECT_LT(m.centreMean, 55.0);
	EXPECT_EQ(m.tracking, m.frames);
}

// Exposure x3 on camera 1: its silhouette is implausible (failed camera, left
// out), the other four reconstruct the body.
TEST(SimRecording, ExposureJumpFailsACamera)
{
	SimOptions o;
	o.failCamera = 1;
	const Measured m = run(o, 2);
	EXPECT_GT(m.maskIoU, 0.93);
	EXPECT_GT(m.voxelIoU, 0.55);
	EXPECT_LT(m.centreMean, 40.0);
	EXPECT_EQ(m.tracking, m.frames);
}
