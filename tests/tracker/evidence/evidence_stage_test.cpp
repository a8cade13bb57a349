// SPDX-License-Identifier: Apache-2.0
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
	AppearanceModel model;
	Scene() { EXPECT_TRUE(model.init(makeShapes(renderer.parts()), kBones).isOk()); }
};

Scene &scene()
{
	static Scene s;
	return s;
}

} // namespace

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

// A camera missing while the others learnt the background (dead at start,
// reconnected later) learns its own background when it comes: the stage
// does not go back to Learning for it, the camera is left out until its
// background is in, then used.
TEST(EvidenceStage, LateCameraLearnsAloneWithoutHoldingTheOthers)
{
	Scene &s = scene();
	EvidenceConfig cfg;
	cfg.silhouette.learnFrames = 3;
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
	std::vector<ImageView> without = views;
	without[2].data = nullptr;
	for (int i = 0; i < 3; i++) {
		ASSERT_TRUE(stage.step(without, {}, out).isOk());
		EXPECT_EQ(out.state, EvidenceState::Learning) << i;
	}
	BlobMixture cand;
	s.model.generate(bones, cand);
	ASSERT_TRUE(stage.step(without, { &cand, 1 }, out).isOk());
	EXPECT_NE(out.state, EvidenceState::Learning);
	EXPECT_EQ(out.camerasUsed, 4);
	// Camera 2 comes: three frames learning it, the stage keeps going on four.
	for (int i = 0; i < 3; i++) {
		ASSERT_TRUE(stage.step(views, { &cand, 1 }, out).isOk());
		EXPECT_NE(out.state, EvidenceState::Learning) << i;
		EXPECT_EQ(out.camerasUsed, 4) << i;
	}
	ASSERT_TRUE(stage.step(views, { &cand, 1 }, out).isOk());
	EXPECT_EQ(out.camerasUsed, 5) << "its background is in: used";
}
