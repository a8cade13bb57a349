// SPDX-License-Identifier: Apache-2.0
#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/evidence/evidence.h"

#include "synthetic_scene.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;

namespace {

struct Scene {
	common::Rig rig = makeRig(5);
	Renderer renderer{ rig };
	AppearanceModel model;    // colours not learnt yet (start-up)
	AppearanceModel coloured; // colours learnt
	Scene()
	{
		EXPECT_TRUE(model.init(makeShapes(renderer.parts()), kBones).isOk());
		EXPECT_TRUE(coloured.init(makeShapes(renderer.parts(), 0.01f), kBones).isOk());
	}
};

Scene &scene()
{
	static Scene s;
	return s;
}

BlobMixture mixtureOf(const PoseParams &p, bool colour = false)
{
	BoneFrame bones[kBones];
	poseBones(p, bones);
	BlobMixture m;
	(colour ? scene().coloured : scene().model).generate(bones, m);
	return m;
}

struct Errors {
	double mean = 0, max = 0;
};

Errors centreErrors(const BlobMixture &fit, const BlobMixture &truth)
{
	Errors e;
	for (int i = 0; i < truth.count; i++) {
		const double d = (fit.mean[size_t(i)] - truth.mean[size_t(i)]).norm();
		e.mean += d / truth.count;
		e.max = std::max(e.max, d);
	}
	return e;
}

// Voxels of frame `frame` from the true masks (camera `dead` missing).
void carveFrame(int frame, int dead, VoxelSet &set, bool subject = true)
{
	Scene &s = scene();
	static VoxelCarver carver;
	static bool ready = false;
	if (!ready) {
		ASSERT_TRUE(carver.init(s.rig, VoxelConfig{}).isOk());
		ready = true;
	}
	carver.initOutput(set);
	BoneFrame bones[kBones];
	poseBones(motion(frame), bones);
	Frame f;
	RenderOptions o;
	o.subject = subject;
	s.renderer.render(bones, o, f);
	std::vector<const uint8_t *> masks;
	for (size_t c = 0; c < f.mask.size(); c++)
		masks.push_back(int(c) == dead ? nullptr : f.mask[c].data());
	const std::vector<ImageView> views = f.views();
	ASSERT_TRUE(carver.step(masks, views, set).isOk());
}

PoseParams perturbed(int frame, float dPhase, float dRoot, float dYaw)
{
	PoseParams p = motion(frame);
	p.phase = std::fmod(p.phase + dPhase + 1.f, 1.f);
	p.root += Eigen::Vector3f(dRoot, 0.3f * dRoot, -0.7f * dRoot);
	p.yaw += dYaw;
	return p;
}

} // namespace

TEST(Fit, CentresFromTruePoseInit)
{
	VoxelSet set;
	carveFrame(9, -1, set);
	BlobFitter fitter;
	ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
	const BlobMixture truth = mixtureOf(motion(9));
	FitResult r;
	ASSERT_TRUE(fitter.fit(set.fit, { &truth, 1 }, r).isOk());
	const Errors e = centreErrors(r.mixture, truth);
	std::printf(
		"fit from true pose: centre error mean %.1f mm max %.1f mm, quality %.3f (explained %.3f shape %.3f), %d supported\n",
		e.mean, e.max, r.quality, r.explained, r.shape, r.supportedBlobs);
	EXPECT_LT(e.mean, 30.0);
	EXPECT_LT(e.max, 70.0);
	EXPECT_FALSE(r.lost);
	EXPECT_EQ(r.supportedBlobs, truth.count);
}

// maxLimit bounds all but `outliers` blobs: with large initial errors a thin
// limb next to a same-coloured torso can be absorbed by it (hence the several
// candidate initialisations of §6.1).
void perturbedRun(bool colour, float dPhase, float dRoot, float dYaw, double meanLimit, double maxLimit, int outliers)
{
	for (int frame : { 3, 12, 20 }) {
		VoxelSet set;
		carveFrame(frame, -1, set);
		BlobFitter fitter;
		ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
		const BlobMixture truth = mixtureOf(motion(frame));
		const BlobMixture init = mixtureOf(perturbed(frame, dPhase, dRoot, dYaw), colour);
		FitResult r;
		ASSERT_TRUE(fitter.fit(set.fit, { &init, 1 }, r).isOk());
		const Errors e0 = centreErrors(init, truth);
		const Errors e = centreErrors(r.mixture, truth);
		std::printf(
			"frame %d %s init %.0f mm mean off: fit error mean %.1f mm max %.1f mm, q %.3f (%.3f %.3f)\n",
			frame, colour ? "coloured" : "uncoloured", e0.mean, e.mean, e.max, r.quality, r.explained,
			r.shape);
		if (getenv("FIT_DEBUG"))
			for (int i = 0; i < truth.count; i++)
				std::printf("  blob %d err %.1f w %.3f colour %.2f %.2f %.2f var %.4f\n", i,
					    (r.mixture.mean[size_t(i)] - truth.mean[size_t(i)]).norm(),
					    r.mixture.weight[size_t(i)], r.mixture.colour[size_t(i)].x(),
					    r.mixture.colour[size_t(i)].y(), r.mixture.colour[size_t(i)].z(),
					    r.mixture.colourVar[size_t(i)]);
		int over = 0;
		for (int i = 0; i < truth.count; i++)
			over += (r.mixture.mean[size_t(i)] - truth.mean[size_t(i)]).norm() > maxLimit;
		EXPECT_LT(e.mean, meanLimit);
		EXPECT_LE(over, outliers);
		EXPECT_FALSE(r.lost);
	}
}

TEST(Fit, CentresFromPerturbedInitStartUp) { perturbedRun(false, 0.03f, 40.f, 0.08f, 15.0, 40.0, 0); }

TEST(Fit, CentresFromPerturbedInitLearntColours) { perturbedRun(true, 0.06f, 60.f, 0.15f, 25.0, 60.0, 1); }

TEST(Fit, DeadCamera)
{
	VoxelSet set;
	carveFrame(12, 3, set);
	BlobFitter fitter;
	ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
	const BlobMixture truth = mixtureOf(motion(12));
	const BlobMixture init = mixtureOf(perturbed(12, 0.05f, 50.f, 0.1f));
	FitResult r;
	ASSERT_TRUE(fitter.fit(set.fit, { &init, 1 }, r).isOk());
	const Errors e = centreErrors(r.mixture, truth);
	std::printf("dead camera 3: fit error mean %.1f mm max %.1f mm, q %.3f\n", e.mean, e.max, r.quality);
	EXPECT_LT(e.mean, 40.0);
	EXPECT_FALSE(r.lost);
}

TEST(Fit, BestCandidateWins)
{
	VoxelSet set;
	carveFrame(15, -1, set);
	BlobFitter fitter;
	ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
	const BlobMixture truth = mixtureOf(motion(15));
	// The last pose is far off (fast motion); one VLMM prediction is close.
	const BlobMixture cands[3] = { mixtureOf(perturbed(15, 0.45f, 150.f, 0.8f)),
				       mixtureOf(perturbed(15, 0.03f, 30.f, 0.05f)),
				       mixtureOf(perturbed(15, -0.3f, -200.f, -0.5f)) };
	FitResult r;
	ASSERT_TRUE(fitter.fit(set.fit, cands, r).isOk());
	const Errors e = centreErrors(r.mixture, truth);
	std::printf("3 candidates: winner %d, error mean %.1f mm, q %.3f\n", r.candidate, e.mean, r.quality);
	EXPECT_EQ(r.candidate, 1);
	EXPECT_LT(e.mean, 35.0);
}

TEST(Fit, LostWithoutSubjectOrWithAWrongModel)
{
	VoxelSet set;
	carveFrame(15, -1, set, false);
	BlobFitter fitter;
	ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
	const BlobMixture init = mixtureOf(motion(15));
	FitResult r;
	ASSERT_TRUE(fitter.fit(set.fit, { &init, 1 }, r).isOk());
	EXPECT_TRUE(r.lost);
	EXPECT_LT(r.volume, FitConfig{}.minVolume);

	// A subject but a mixture one metre away: the few iterations cannot pull
	// it over, the fit is poor.
	carveFrame(15, -1, set);
	PoseParams far = motion(15);
	far.root.x() += 1000.f;
	far.phase += 0.5f;
	const BlobMixture wrong = mixtureOf(far);
	FitConfig cfg;
	cfg.iterations = 0;
	cfg.screenIterations = 1;
	ASSERT_TRUE(fitter.init(set.fit.capacity, cfg).isOk());
	ASSERT_TRUE(fitter.fit(set.fit, { &wrong, 1 }, r).isOk());
	std::printf("1 m off, 1 iteration: quality %.3f (%.3f %.3f) lost %d\n", r.quality, r.explained, r.shape,
		    int(r.lost));
	EXPECT_TRUE(r.lost);
}

TEST(Fit, RejectsBadCandidates)
{
	VoxelSet set;
	carveFrame(1, -1, set);
	BlobFitter fitter;
	ASSERT_TRUE(fitter.init(set.fit.capacity, FitConfig{}).isOk());
	FitResult r;
	EXPECT_FALSE(fitter.fit(set.fit, {}, r).isOk());
	BlobMixture a = mixtureOf(motion(1)), b = a;
	b.count = 3;
	const BlobMixture two[2] = { a, b };
	EXPECT_FALSE(fitter.fit(set.fit, two, r).isOk());
}
