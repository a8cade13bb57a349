// SPDX-License-Identifier: Apache-2.0
// The frame loop on the simulated rig: frame sets flow from the sim trigger
// and cameras through a processor to the sinks; stage timings, deadline
// misses and sink failures are counted; the threaded runner drives the same
// loop.
#include "loop.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "pirouette/common/rig.h"
#include "pirouette/sim/world.h"

#include "../hal/sim/sim_test_util.h"
#include "../hal/v4l2/manual_clock.h"

using namespace pirouette;
using namespace pirouette::firmware;
using hal::test::ManualClock;

namespace {

class StubProcessor : public FrameProcessor
{
public:
	ManualClock *perf = nullptr;
	int64_t costNs = 1'000'000;
	std::atomic<int> calls{ 0 };
	int withImages = 0;
	Status process(const FrameInput &in, hal::PoseMessage &out, StageTimes &times) override
	{
		calls++;
		bool all = true;
		for (int c = 0; c < in.cameraCount; ++c)
			all = all && in.images[size_t(c)].data != nullptr;
		withImages += all;
		if (perf)
			perf->advance(costNs);
		times.evidenceNs = costNs;
		out.status = hal::kPoseTracking;
		out.confidence = 0.5f;
		return Status::ok();
	}
};

class CountingSink : public hal::PoseSink
{
public:
	int published = 0;
	bool fail = false;
	uint64_t lastSeq = 0;
	const char *name() const override { return "count"; }
	Status publish(const hal::PoseMessage &p) override
	{
		published++;
		lastSeq = p.frameSeq;
		return fail ? Status::error(-ENOBUFS, "full") : Status::ok();
	}
};

struct SimRig {
	common::Rig rig;
	sim::SimWorld world;
	std::array<hal::Camera *, kMaxCameras> cams{};
	int n = 0;
	SimRig()
	{
		std::string err;
		EXPECT_TRUE(common::loadRig(std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/sim4.yaml", rig, &err))
			<< err;
		sim::SimConfig sc;
		sc.backgroundFrames = 5;
		EXPECT_TRUE(world.init(rig, sc, nullptr));
		n = world.cameraCount();
		sim::test::startAll(world);
		for (int c = 0; c < n; ++c)
			cams[size_t(c)] = &world.camera(c);
		// The first trigger slot is at 1 s of virtual time.
		world.clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
	}
};

} // namespace

TEST(FrameLoop, FramesFlowFromSimRigToSinks)
{
	SimRig r;
	ManualClock perf;
	StubProcessor proc;
	proc.perf = &perf;
	CountingSink a, b;
	hal::PoseSink *sinks[2] = { &a, &b };
	FrameLoop loop;
	ASSERT_TRUE(loop.init(r.world.trigger(), r.cams.data(), r.n, r.world.clock(), perf, proc, sinks, 2));
	for (int i = 0; i < 20; ++i) {
		const Status s = loop.runOnce();
		ASSERT_TRUE(s) << s.message() << " " << s.code();
	}
	EXPECT_EQ(proc.calls.load(), 20);
	EXPECT_EQ(proc.withImages, 20);
	EXPECT_EQ(a.published, 20);
	EXPECT_EQ(b.published, 20);
	EXPECT_EQ(loop.counters().frames, 20u);
	EXPECT_EQ(loop.counters().deadlineMisses, 0u);
	EXPECT_EQ(loop.counters().stage[size_t(Stage::Evidence)].count, 20u);
	EXPECT_EQ(loop.counters().stage[size_t(Stage::Evidence)].maxNs, 1'000'000);
	EXPECT_EQ(loop.lastPose().camerasTotal, r.n);
	EXPECT_EQ(loop.lastPose().camerasUsed, r.n);
	EXPECT_GT(loop.lastPose().publishNs, 0);
	EXPECT_EQ(a.lastSeq, loop.lastPose().frameSeq);
}

TEST(FrameLoop, DeadlineMissesAndSinkErrorsAreCounted)
{
	SimRig r;
	ManualClock perf;
	StubProcessor proc;
	proc.perf = &perf;
	proc.costNs = kFrameBudgetNs + 1;
	CountingSink a;
	a.fail = true;
	hal::PoseSink *sinks[1] = { &a };
	FrameLoop loop;
	ASSERT_TRUE(loop.init(r.world.trigger(), r.cams.data(), r.n, r.world.clock(), perf, proc, sinks, 1));
	for (int i = 0; i < 5; ++i) {
		const Status s = loop.runOnce();
		ASSERT_TRUE(s) << s.message() << " " << s.code();
	}
	EXPECT_EQ(loop.counters().deadlineMisses, 5u);
	EXPECT_EQ(loop.counters().sinkErrors, 5u);
	EXPECT_TRUE(loop.lastPose().status & hal::kPoseDeadlineMiss);
	EXPECT_EQ(loop.counters().stage[size_t(Stage::Evidence)].overBudget, 5u);
}

TEST(FrameLoop, BudgetTableCoversEveryStage)
{
	for (size_t i = 0; i < kStageBudgets.size(); ++i) {
		EXPECT_EQ(size_t(kStageBudgets[i].stage), i);
		EXPECT_GT(kStageBudgets[i].budgetNs, 0);
	}
	int64_t processing = 0;
	for (const auto &b : kStageBudgets)
		if (b.stage != Stage::Acquire)
			processing += b.budgetNs;
	EXPECT_LT(processing, kFrameBudgetNs);
}
