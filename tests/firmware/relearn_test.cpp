// SPDX-License-Identifier: Apache-2.0
// Background re-learn on the simulated rig (runFirmware, sim board): on
// command (the SIGUSR1 flag; the MQTT command takes the same path in the
// supervisor) and by itself once the scene has been empty for
// tracker.relearn_empty_s.
#include <atomic>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/model/model.h"

#include "../hal/sim/sim_test_util.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

// Empty-scene slots at the start: the background is learnt from the first
// 20 (SilhouetteConfig::learnFrames). Kept short: every frame costs under ASan.
constexpr uint64_t kBackground = 22;

// The walker in front of the cameras for slots [from, to), an empty scene
// otherwise; `at` fires once at slot `atSlot` (the operator's command).
struct VisitSource : sim::SceneSource {
	uint64_t from = 0, to = 0;
	uint64_t atSlot = UINT64_MAX;
	std::atomic<bool> *flag = nullptr;
	sim::BodyShape shape;
	void sceneAt(uint64_t slot, int64_t t, bool background, sim::Scene &out) override
	{
		if (slot == atSlot && flag)
			flag->store(true);
		if (background || slot < from || slot >= to)
			return;
		sim::Skeleton s = sim::syntheticWalker(double(t - sim::SimWorld::kFirstSlotNs) * 1e-9);
		sim::buildBody(s, shape, out);
	}
};

// Every pose the loop published.
struct Poses final : hal::PoseSink {
	std::vector<hal::PoseMessage> all;
	const char *name() const override { return "poses"; }
	Status publish(const hal::PoseMessage &p) override
	{
		all.push_back(p);
		return Status::ok();
	}
};

struct Result {
	firmware::RunReport rep;
	Poses poses;
	// Frame sequence of the first pose learning the background after the
	// first learning phase (-1: none).
	int64_t relearnSeq() const
	{
		for (const hal::PoseMessage &p : poses.all)
			if (p.frameSeq > kLearnFrames && (p.status & hal::kPoseLearningBackground))
				return int64_t(p.frameSeq);
		return -1;
	}
	static constexpr uint64_t kLearnFrames = 20;
};

bool run(VisitSource &src, uint64_t frames, double relearnEmptyS, std::atomic<bool> *relearn, Result &out,
	 std::string &err)
{
	sim::SimWorld world;
	const common::Rig rig = sim::test::smallRig(2, 96, 72);
	sim::SimConfig sc;
	sc.backgroundFrames = int(kBackground);
	if (!world.init(rig, sc, &src)) {
		err = "sim world";
		return false;
	}
	sim::test::startAll(world);
	hal::MonotonicClock perf;
	firmware::BoardIo io;
	io.trigger = &world.trigger();
	io.cameraCount = 2;
	for (int c = 0; c < 2; ++c)
		io.cameras[size_t(c)] = &world.camera(c);
	io.clock = &world.clock();
	io.perfClock = &perf;
	firmware::FirmwareConfig cfg;
	cfg.tracker.model = testing::TempDir() + "/relearn_" + std::to_string(::getpid()) + ".pmdl";
	image::Diagnostic why;
	if (!model::writeModelImage(model::exampleModel(), cfg.tracker.model, {}, &why)) {
		err = why.message();
		return false;
	}
	cfg.tracker.particles = 20;
	cfg.tracker.relearnEmptyS = relearnEmptyS;
	firmware::RunOptions opts;
	opts.frames = frames;
	opts.relearn = relearn;
	opts.observer = &out.poses;
	const bool ok = firmware::runFirmware(cfg, rig, opts, io, out.rep, &err);
	::unlink(cfg.tracker.model.c_str());
	return ok;
}

TEST(Relearn, OnCommand)
{
	VisitSource src;
	src.from = kBackground;
	src.to = kBackground + 8;
	std::atomic<bool> relearn{ false };
	src.flag = &relearn;
	src.atSlot = 32; // the walker has left
	Result r;
	std::string err;
	ASSERT_TRUE(run(src, 36, 0.0, &relearn, r, err)) << err;
	EXPECT_EQ(r.rep.frames, 36u);
	EXPECT_EQ(r.rep.backgroundRelearns, 1u);
	const int64_t at = r.relearnSeq();
	EXPECT_GE(at, 32);
	EXPECT_LE(at, 34) << "taken within a frame or two of the command";
	EXPECT_NE(firmware::formatReport(r.rep).find("background re-learnt 1 times"), std::string::npos);
	EXPECT_FALSE(relearn.load()) << "the supervisor took the request";
}

TEST(Relearn, ByItselfOnceTheSceneWasEmptyLongEnough)
{
	// Walker for slots 22-29, then empty: 0.3 s = 9 empty frames at 30 Hz.
	VisitSource src;
	src.from = kBackground;
	src.to = kBackground + 8;
	Result on, off;
	std::string err;
	ASSERT_TRUE(run(src, 42, 0.3, nullptr, on, err)) << err;
	EXPECT_EQ(on.rep.backgroundRelearns, 1u);
	// The walker's frames were not empty (else the count would have run
	// out at slot 29, 9 frames after learning).
	EXPECT_EQ(on.relearnSeq(), int64_t(kBackground + 8 + 9)) << "9 empty frames after the walker left";
	ASSERT_TRUE(run(src, 42, 0.0, nullptr, off, err)) << err;
	EXPECT_EQ(off.rep.backgroundRelearns, 0u) << "relearn_empty_s 0: only on command";
	EXPECT_EQ(off.relearnSeq(), -1);
}

} // namespace
