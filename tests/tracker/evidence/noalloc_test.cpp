// SPDX-License-Identifier: Apache-2.0
// Proves the evidence stage does not allocate after init(): the allocation
// tripwire (counting operator new and, outside ASan, malloc hooks plus Eigen's
// EIGEN_RUNTIME_NO_MALLOC guard), armed over a long run of frames that goes
// through every path (tracking, dead camera, failed camera, no data, lost,
// several candidates).
#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/evidence/evidence.h"

#include "synthetic_scene.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;
namespace tripwire = pirouette::common::tripwire;

TEST(EvidenceNoAlloc, LongRun)
{
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
	const int frames = 300;
#else
	const int frames = 60;
#endif
	const common::Rig rig = makeRig(5);
	Renderer renderer(rig);
	AppearanceModel model;
	ASSERT_TRUE(model.init(makeShapes(renderer.parts()), kBones).isOk());
	EvidenceConfig cfg;
	cfg.silhouette.learnFrames = 3;
	// The arm search on (upper arm and forearm blobs of the scene's arms).
	cfg.fit.armSearch.bones[0][0] = 3;
	cfg.fit.armSearch.bones[0][1] = 5;
	cfg.fit.armSearch.bones[1][0] = 4;
	cfg.fit.armSearch.bones[1][1] = 6;
	EvidenceStage stage;
	ASSERT_TRUE(stage.init(rig, model.blobCount(), cfg).isOk());

	// Frames rendered before arming: backgrounds and a few poses.
	BoneFrame bones[kBones];
	poseBones(motion(0), bones);
	Frame empty;
	RenderOptions o;
	o.subject = false;
	o.noiseSigma = 3.f;
	renderer.render(bones, o, empty);
	std::vector<Frame> scenes(4);
	std::vector<std::vector<ImageView>> views(4);
	BlobMixture cands[4][3];
	for (int i = 0; i < 4; i++) {
		poseBones(motion(5 * i), bones);
		RenderOptions so;
		so.noiseSigma = 3.f;
		so.seed = uint64_t(i + 9);
		renderer.render(bones, so, scenes[size_t(i)]);
		views[size_t(i)] = scenes[size_t(i)].views();
		for (int c = 0; c < 3; c++) {
			PoseParams p = motion(5 * i - c);
			p.root.x() += 40.f * float(c);
			poseBones(p, bones);
			model.generate(bones, cands[i][c]);
		}
	}
	const std::vector<ImageView> emptyViews = empty.views();
	std::vector<uint8_t> white(320 * 240 * 3, 255);

	EvidenceOutput out;
	for (int i = 0; i < cfg.silhouette.learnFrames; i++)
		ASSERT_TRUE(stage.step(emptyViews, {}, out).isOk());

	// Warm-up frame (first use of every path), then arm.
	ASSERT_TRUE(stage.step(views[0], { cands[0], 3 }, out).isOk());
	tripwire::reset();
	tripwire::arm();
	int tracking = 0, lost = 0, noData = 0;
	for (int f = 0; f < frames; f++) {
		const int s = f % 4;
		std::vector<ImageView> &v = views[size_t(s)];
		const ImageView keep1 = v[1], keep3 = v[3];
		if (f % 7 == 3)
			v[3].data = nullptr; // dead camera
		if (f % 11 == 5)
			v[1].data = white.data(); // failed camera
		Status st;
		if (f % 13 == 6) {
			std::vector<ImageView> &e = const_cast<std::vector<ImageView> &>(emptyViews);
			st = stage.step(e, { cands[s], 1 }, out); // nobody there: lost
		} else if (f % 17 == 8) {
			const ImageView only[1] = { v[0] };
			st = stage.step(only, { cands[s], 1 }, out); // 4 missing: no data
		} else {
			st = stage.step(v, { cands[s], size_t(1 + f % 3) }, out);
		}
		v[1] = keep1;
		v[3] = keep3;
		ASSERT_TRUE(st.isOk()) << st.message();
		tracking += out.state == EvidenceState::Tracking;
		lost += out.state == EvidenceState::Lost;
		noData += out.state == EvidenceState::NoData;
	}
	tripwire::disarm();
	std::printf("%d frames: %d tracking, %d lost, %d no data; %llu allocations\n", frames, tracking, lost, noData,
		    static_cast<unsigned long long>(tripwire::allocations()));
	EXPECT_EQ(tripwire::allocations(), 0u) << "last allocation: " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_GT(tracking, frames / 2);
	EXPECT_GT(lost, 0);
	EXPECT_GT(noData, 0);
}
