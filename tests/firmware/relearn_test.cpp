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

struct Result {
	firmware::RunReport rep;
	std::vector<hal::StatusRecord> records;
};

bool run(VisitSource &src, uint64_t frames, double relearnEmptyS, std::atomic<bool> *relearn, Result &out,
	 std::string &err)
{
	sim::SimWorld world;
	const common::Rig rig = sim::test::smallRig(3, 96, 72);
	if (!world.init(rig, sim::SimConfig{}, &src)) {
		err = "sim world";
		return false;
	}
	sim::test::startAll(world);
	hal::MonotonicClock perf;
	firmware::BoardIo io;
	io.trigger = &world.trigger();
	io.cameraCount = 3;
	for (int c = 0; c < 3; ++c)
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
	const bool ok = firmware::runFirmware(cfg, rig, opts, io, out.rep, &err);
	::unlink(cfg.tracker.model.c_str());
	return ok;
}

// The sim config's 30 background slots: the background is learnt from the
// first 20 (SilhouetteConfig::learnFrames).
constexpr uint64_t kBackground = 30;

TEST(Relearn, OnCommand)
{
	VisitSource src;
	src.from = kBackground;
	src.to = kBackground + 30;
	std::atomic<bool> relearn{ false };
	src.flag = &relearn;
	src.atSlot = 70; // the walker has left
	Result r;
	std::string err;
	ASSERT_TRUE(run(src, 100, 0.0, &relearn, r, err)) << err;
	EXPECT_EQ(r.rep.frames, 100u);
	EXPECT_EQ(r.rep.backgroundRelearns, 1u);
	EXPECT_NE(firmware::formatReport(r.rep).find("background re-learnt 1 times"), std::string::npos);
	EXPECT_FALSE(relearn.load()) << "the supervisor took the request";
}

TEST(Relearn, ByItselfOnceTheSceneWasEmptyLongEnough)
{
	// Walker for 30 slots, then empty: 1.0 s = 30 empty frames at 30 Hz.
	VisitSource src;
	src.from = kBackground;
	src.to = kBackground + 30;
	Result before, after, off;
	std::string err;
	// Up to slot 85: 25 empty frames since the walker left -- not yet (and
	// the walker's frames were not empty, or the count would have run out).
	ASSERT_TRUE(run(src, 85, 1.0, nullptr, before, err)) << err;
	EXPECT_EQ(before.rep.backgroundRelearns, 0u);
	ASSERT_TRUE(run(src, 100, 1.0, nullptr, after, err)) << err;
	EXPECT_EQ(after.rep.backgroundRelearns, 1u);
	ASSERT_TRUE(run(src, 100, 0.0, nullptr, off, err)) << err;
	EXPECT_EQ(off.rep.backgroundRelearns, 0u) << "relearn_empty_s 0: only on command";
}

} // namespace
