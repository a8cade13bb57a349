// SPDX-License-Identifier: Apache-2.0
// Recording round trip: sim -> capture() -> files -> Recording -> replay
// Trigger/Cameras, with faults visible on both sides.
#include "pirouette/replay/replay.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "pirouette/replay/writer.h"

#include "../sim/sim_test_util.h"

using namespace pirouette;
using namespace pirouette::sim::test;
namespace fs = std::filesystem;

namespace {

std::string tmpDir(const char *name)
{
	return testing::TempDir() + "/hal_replay_" + name + "_" + std::to_string(::getpid());
}

struct Keep : replay::CaptureHook {
	// Copies of what the sim delivered, per row and camera (empty = dropped).
	std::vector<std::vector<std::vector<uint8_t>>> frames;
	std::vector<std::vector<int64_t>> mids;
	int n = 0;
	std::vector<std::vector<uint8_t>> last;
	void masksFor(const hal::FrameBuffer *const *f, int cams, const uint8_t **) override
	{
		n = cams;
		frames.emplace_back(static_cast<size_t>(cams));
		mids.emplace_back(static_cast<size_t>(cams), -1);
		for (int i = 0; i < cams; ++i)
			if (f[i]) {
				frames.back()[static_cast<size_t>(i)].assign(f[i]->data, f[i]->data + f[i]->bytes);
				mids.back()[static_cast<size_t>(i)] = f[i]->exposureMidNs;
			}
	}
	bool onRow(uint64_t frame, uint64_t, bool background, replay::RecordingWriter &w) override
	{
		if (!background) {
			const double p[3] = { 1.0 * static_cast<double>(frame), 2.0, 3.0 };
			w.addGroundTruth(frame, "pelvis", p);
		}
		return true;
	}
};

// Renders `slots` slots of a 2-camera sim (camera 1 drops slot 3, pulse 5
// missed) into `dir`.
void makeRecording(const std::string &dir, Keep &keep, uint64_t slots = 8)
{
	sim::SimWorld world;
	WalkerSource src;
	sim::SimConfig cfg;
	cfg.backgroundFrames = 2;
	cfg.cameras.resize(2);
	cfg.cameras[1].dropFrames = { 3 };
	cfg.missedPulses = { 5 };
	ASSERT_TRUE(world.init(smallRig(2, 40, 30), cfg, &src).isOk());
	startAll(world);
	hal::Camera *cams[2] = { &world.camera(0), &world.camera(1) };
	replay::RecordingWriter w;
	std::string err;
	ASSERT_TRUE(w.begin(dir, world.rig(), true, &err).isOk()) << err;
	replay::CaptureOptions co;
	co.slots = slots;
	co.backgroundSlots = 2;
	replay::CaptureStats st;
	ASSERT_TRUE(replay::capture(world.trigger(), cams, 2, world.clock(), co, w, &keep, st, &err).isOk()) << err;
	EXPECT_EQ(st.dropped[1], 1u);
	replay::RecordingMeta meta;
	meta.generator = "test";
	ASSERT_TRUE(w.finish(meta, &err).isOk()) << err;
	EXPECT_FALSE(fs::exists(w.tmpDir()));
}

std::string slurp(const std::string &p)
{
	std::ifstream in(p);
	std::stringstream s;
	s << in.rdbuf();
	return s.str();
}

} // namespace

TEST(Replay, RoundTripThroughFilesAndHal)
{
	const std::string dir = tmpDir("rt");
	Keep keep;
	makeRecording(dir, keep);
	replay::Recording rec;
	std::string err;
	ASSERT_TRUE(rec.open(dir, &err).isOk()) << err;
	ASSERT_EQ(rec.rows().size(), 7u); // 8 slots, pulse 5 missed
	EXPECT_EQ(rec.backgroundFrames(), 2);
	EXPECT_EQ(rec.rows()[5].triggerSeq, 6u); // the jump
	EXPECT_EQ(rec.rows()[3].dropped[1], 1);
	EXPECT_EQ(rec.cameraCount(), 2);

	hal::VirtualClock clock;
	replay::ReplaySession session(rec, clock, replay::Timing::AsFastAsPossible);
	ASSERT_TRUE(session.trigger().configure(hal::TriggerConfig{}).isOk());
	ASSERT_TRUE(session.trigger().start().isOk());
	for (int i = 0; i < 2; ++i) {
		hal::CameraConfig cc;
		cc.width = 40;
		cc.height = 30;
		ASSERT_TRUE(session.camera(i).configure(cc).isOk());
		ASSERT_TRUE(session.camera(i).start().isOk());
	}
	size_t row = 0;
	hal::TriggerEdge e;
	while (session.trigger().waitEdge(e, 0).isOk()) {
		EXPECT_EQ(e.seq, rec.rows()[row].triggerSeq);
		for (int i = 0; i < 2; ++i) {
			const auto &orig = keep.frames[row][static_cast<size_t>(i)];
			if (orig.empty())
				continue; // dropped: the replay camera skips it
			hal::FrameBuffer f;
			ASSERT_TRUE(session.camera(i).dequeue(f, 0).isOk());
			EXPECT_EQ(f.triggerSeq, e.seq);
			// Lossless: the replayed pixels are the simulated ones.
			EXPECT_TRUE(std::equal(orig.begin(), orig.end(), f.data)) << "row " << row << " camera " << i;
			// Same timing relative to the edge as recorded.
			EXPECT_EQ(f.exposureMidNs - e.timestampNs,
				  keep.mids[row][static_cast<size_t>(i)] - rec.rows()[row].triggerNs);
			if (i == 1 && row == 4) {
				EXPECT_NE(f.flags & hal::kFrameGapBefore, 0u); // after the drop
			}
			ASSERT_TRUE(session.camera(i).release(f).isOk());
		}
		++row;
	}
	EXPECT_EQ(row, 7u);
	hal::FrameBuffer f;
	EXPECT_EQ(session.camera(0).dequeue(f, 0).code(), -ENODATA);
	EXPECT_EQ(clock.nowNs(), 0); // as fast as possible: the clock was never slept on

	std::vector<replay::GroundTruthFrame> gt;
	std::array<const char *, 15> names{ "pelvis",  "thorax",  "head",    "l_shoulder", "r_shoulder",
					    "l_elbow", "r_elbow", "l_wrist", "r_wrist",    "l_hip",
					    "r_hip",   "l_knee",  "r_knee",  "l_ankle",    "r_ankle" };
	ASSERT_TRUE(rec.loadGroundTruth(names, gt, &err).isOk()) << err;
	ASSERT_EQ(gt.size(), 5u);
	EXPECT_EQ(gt[0].frame, 2u);
	EXPECT_TRUE(gt[0].present[0]);
	EXPECT_DOUBLE_EQ(gt[0].jointsMm[0][0], 2.0);
	fs::remove_all(dir);
}

TEST(Replay, RecordedTimingSleepsOnTheClock)
{
	const std::string dir = tmpDir("timing");
	Keep keep;
	makeRecording(dir, keep, 5);
	replay::Recording rec;
	ASSERT_TRUE(rec.open(dir).isOk());
	hal::VirtualClock clock(5'000'000'000);
	replay::ReplaySession session(rec, clock, replay::Timing::Recorded);
	ASSERT_TRUE(session.trigger().configure(hal::TriggerConfig{}).isOk());
	ASSERT_TRUE(session.trigger().start().isOk());
	hal::CameraConfig cc;
	cc.width = 40;
	cc.height = 30;
	ASSERT_TRUE(session.camera(0).configure(cc).isOk());
	ASSERT_TRUE(session.camera(0).start().isOk());
	hal::TriggerEdge e0, e1;
	ASSERT_TRUE(session.trigger().waitEdge(e0, 1'000'000'000).isOk());
	EXPECT_EQ(e0.timestampNs, 5'000'000'000);
	// Too short a timeout: -EAGAIN, and the clock moved by the timeout.
	EXPECT_EQ(session.trigger().waitEdge(e1, 10 * kMs).code(), -EAGAIN);
	EXPECT_EQ(clock.nowNs(), 5'010'000'000);
	ASSERT_TRUE(session.trigger().waitEdge(e1, 100 * kMs).isOk());
	EXPECT_EQ(e1.timestampNs - e0.timestampNs, rec.rows()[1].triggerNs - rec.rows()[0].triggerNs);
	EXPECT_EQ(clock.nowNs(), e1.timestampNs);
	hal::FrameBuffer f;
	ASSERT_TRUE(session.camera(0).dequeue(f, 100 * kMs).isOk()); // frame of edge 0, already due
	EXPECT_EQ(f.triggerSeq, 0u);
	fs::remove_all(dir);
}

TEST(Replay, SameSeedSameFilesAndErrorsNameTheFile)
{
	const std::string a = tmpDir("a"), b = tmpDir("b");
	Keep k1, k2;
	makeRecording(a, k1, 4);
	makeRecording(b, k2, 4);
	EXPECT_EQ(slurp(a + "/frames.csv"), slurp(b + "/frames.csv"));
	EXPECT_EQ(slurp(a + "/cam0/000003.png"), slurp(b + "/cam0/000003.png"));
	EXPECT_FALSE(slurp(a + "/cam0/000003.png").empty());

	// Existing directory without overwrite: refused, nothing touched.
	replay::RecordingWriter w;
	std::string err;
	EXPECT_FALSE(w.begin(a, smallRig(2, 40, 30), false, &err).isOk());
	EXPECT_NE(err.find(a), std::string::npos);

	// A broken frames.csv: file and line in the message.
	std::string csv = slurp(a + "/frames.csv");
	csv.replace(csv.find("\n1,") + 1, 1, "7");
	std::ofstream(a + "/frames.csv") << csv;
	replay::Recording rec;
	EXPECT_FALSE(rec.open(a, &err).isOk());
	EXPECT_NE(err.find(a + "/frames.csv:3: frame"), std::string::npos) << err;

	// A missing PNG: the camera reports -EIO for that frame.
	fs::remove(b + "/cam0/000001.png");
	ASSERT_TRUE(rec.open(b, &err).isOk()) << err;
	hal::VirtualClock clock;
	replay::ReplaySession session(rec, clock, replay::Timing::AsFastAsPossible);
	hal::CameraConfig cc;
	cc.width = 40;
	cc.height = 30;
	ASSERT_TRUE(session.camera(0).configure(cc).isOk());
	ASSERT_TRUE(session.camera(0).start().isOk());
	hal::FrameBuffer f;
	ASSERT_TRUE(session.camera(0).dequeue(f, 0).isOk());
	ASSERT_TRUE(session.camera(0).release(f).isOk());
	EXPECT_EQ(session.camera(0).dequeue(f, 0).code(), -EIO);
	ASSERT_TRUE(session.camera(0).dequeue(f, 0).isOk()); // and goes on with the next one
	EXPECT_EQ(f.triggerSeq, 2u);
	fs::remove_all(a);
	fs::remove_all(b);
}
