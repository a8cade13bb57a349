// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/voxels.h"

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

struct Carved {
	double iou = 0;
	int voxels = 0;
	int fitPoints = 0;
};

// Carves the true masks of frame `frame` (camera `dead` missing, -1 none).
Carved carve(int frame, int dead, const VoxelConfig &cfg, float flipShare = 0.f, int holeCamera = -1)
{
	Scene &s = scene();
	VoxelCarver carver;
	EXPECT_TRUE(carver.init(s.rig, cfg).isOk());
	VoxelSet set;
	carver.initOutput(set);
	BoneFrame bones[kBones];
	poseBones(motion(frame), bones);
	Frame f;
	s.renderer.render(bones, RenderOptions{}, f);
	// Optional silhouette damage: flip a share of pixels.
	Rng rng(7);
	for (auto &m : f.mask)
		for (uint8_t &p : m)
			if (rng.uniform() < flipShare)
				p = uint8_t(!p);
	// Optional: camera `holeCamera` misses the lower half of its silhouette
	// (an occluder, a badly lit region).
	if (holeCamera >= 0)
		std::fill(f.mask[size_t(holeCamera)].begin() + 120 * 320, f.mask[size_t(holeCamera)].end(), 0);
	std::vector<const uint8_t *> masks;
	for (size_t c = 0; c < f.mask.size(); c++)
		masks.push_back(int(c) == dead ? nullptr : f.mask[c].data());
	const std::vector<ImageView> views = f.views();
	EXPECT_TRUE(carver.step(masks, views, set).isOk());
	const float finest = cfg.finestMm;
	const int nx = int(2800 / finest) + 1, ny = int(2200 / finest) + 1, nz = nx;
	const std::vector<uint8_t> truth = s.renderer.trueOccupancy(bones, set.originMm, finest, nx, ny, nz);
	const std::vector<uint8_t> got = rasterise(set, nx, ny, nz);
	std::printf("frame %d dead %d: %d voxels (%u surface, %u full), %d fit points, %u cells, %u camera tests\n",
		    frame, dead, set.count, carver.stats().surfaceVoxels, carver.stats().fullCells, set.fit.count,
		    carver.stats().cellsTested, carver.stats().cameraTests);
	return { iou(truth, got), set.count, set.fit.count };
}

} // namespace

// Occupancy IoU from true masks, with and without a dead camera, is measured
// on simulated recordings (sim_recording_test.cpp: `from true masks`). Here:
// silhouette damage the recordings do not have.
TEST(Voxels, MaskNoiseIsTolerated)
{
	const Carved c = carve(9, -1, VoxelConfig{}, 0.01f);
	std::printf("voxel IoU with 1%% of mask pixels flipped: %.4f\n", c.iou);
	EXPECT_GT(c.iou, 0.75);
}

TEST(Voxels, OneEmptyVoteRecoversASilhouetteHole)
{
	VoxelConfig tolerant;
	tolerant.maxEmptyVotes = 1;
	const Carved a = carve(9, -1, VoxelConfig{}, 0.f, 1);
	const Carved b = carve(9, -1, tolerant, 0.f, 1);
	std::printf("voxel IoU, camera 1 lost half its silhouette: k=0 %.4f, k=1 %.4f\n", a.iou, b.iou);
	EXPECT_GT(b.iou, a.iou + 0.05);
	EXPECT_GT(b.iou, 0.58);
}

TEST(Voxels, RejectsBadConfig)
{
	VoxelCarver carver;
	VoxelConfig cfg;
	cfg.levels = 0;
	EXPECT_FALSE(carver.init(scene().rig, cfg).isOk());
	cfg = VoxelConfig{};
	cfg.maxVoxels = kMaxVoxels + 1;
	EXPECT_FALSE(carver.init(scene().rig, cfg).isOk());
	cfg = VoxelConfig{};
	cfg.minViews = 9;
	EXPECT_FALSE(carver.init(scene().rig, cfg).isOk());
	common::Rig many = makeRig(kMaxCameras + 1, false);
	EXPECT_FALSE(carver.init(many, VoxelConfig{}).isOk());
}
