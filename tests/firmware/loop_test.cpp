// SPDX-License-Identifier: Apache-2.0
// The frame loop on the simulated rig: frame sets flow from the sim trigger
// and cameras through a processor to the sinks; stage timings, deadline
// misses and sink failures are counted; the threaded runner drives the same
// loop.
#include "loop.h"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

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

TEST(FrameLoop, SampleRingKeepsTheRunsCountAndMaximumAfterItWraps)
{
	// An overrun burst early in a long run must stay visible in the report
	// once the ring of the latest samples has wrapped past it.
	SimRig r;
	ManualClock perf;
	StubProcessor proc;
	proc.perf = &perf;
	CountingSink a;
	hal::PoseSink *sinks[1] = { &a };
	LoopConfig lc;
	lc.samples = 4;
	FrameLoop loop;
	ASSERT_TRUE(loop.init(r.world.trigger(), r.cams.data(), r.n, r.world.clock(), perf, proc, sinks, 1, lc));
	for (int i = 0; i < 10; ++i) {
		proc.costNs = i == 1 ? 50'000'000 : 1'000'000;
		const Status s = loop.runOnce();
		ASSERT_TRUE(s) << s.message() << " " << s.code();
	}
	const std::vector<int64_t> &v = loop.samples(Series::Evidence);
	EXPECT_EQ(v.size(), 4u);
	for (int64_t x : v)
		EXPECT_EQ(x, 1'000'000); // the burst left the ring ...
	EXPECT_EQ(loop.sampleTotal(Series::Evidence), 10u);
	EXPECT_EQ(loop.sampleMax(Series::Evidence), 50'000'000); // ... but not the run's maximum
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

// Paced output (`pirouette firmware --realtime`): the sim rig runs on its
// virtual clock as fast as the processor computes; with a Pacer on a "real"
// clock the poses reach the sinks one frame period apart in real time. The
// real clock is a ManualClock the processor advances by its compute time
// (2..30 ms, random), so the test does not depend on the machine's headroom.
namespace {

class RealTimeSink : public hal::PoseSink
{
public:
	const hal::Clock *real = nullptr;
	std::vector<int64_t> at;
	const char *name() const override { return "real-time"; }
	Status publish(const hal::PoseMessage &) override
	{
		at.push_back(real->nowNs());
		return Status::ok();
	}
};

class ComputingProcessor : public FrameProcessor
{
public:
	ManualClock *real = nullptr;
	std::mt19937 rng{ 3 };
	int64_t burstFrom = -1, burstTo = -1, burstNs = 0; // frames [from, to) take burstNs
	int64_t k = 0;
	Status process(const FrameInput &, hal::PoseMessage &out, StageTimes &) override
	{
		const bool burst = k >= burstFrom && k < burstTo;
		real->advance(burst ? burstNs : std::uniform_int_distribution<int64_t>(2'000'000, 30'000'000)(rng));
		k++;
		out.status = hal::kPoseTracking;
		return Status::ok();
	}
};

double meanPeriodMs(const std::vector<int64_t> &t)
{
	return t.size() > 1 ? double(t.back() - t.front()) / double(t.size() - 1) * 1e-6 : 0.0;
}

} // namespace

TEST(FrameLoop, PacedOutputLeavesAtTheFramePeriod)
{
	constexpr double kPeriodMs = 1000.0 / 30.0;
	for (const bool paced : { false, true }) {
		SimRig r;
		ManualClock real(7'000'000'000);
		ComputingProcessor proc;
		proc.real = &real;
		RealTimeSink sink;
		sink.real = &real;
		hal::PoseSink *sinks[1] = { &sink };
		Pacer pacer;
		ASSERT_TRUE(pacer.init(real, 2 * 33'333'333));
		FrameLoop loop;
		ASSERT_TRUE(loop.init(r.world.trigger(), r.cams.data(), r.n, r.world.clock(), real, proc, sinks, 1));
		if (paced)
			loop.setPacer(&pacer);
		for (int i = 0; i < 300; ++i)
			ASSERT_TRUE(loop.runOnce());
		ASSERT_EQ(sink.at.size(), 300u);
		const double mean = meanPeriodMs(sink.at);
		if (!paced) {
			// As fast as it computes: the mean compute time (16 ms), not 33.3.
			EXPECT_LT(mean, kPeriodMs - 10.0);
			continue;
		}
		EXPECT_NEAR(mean, kPeriodMs, 1.0);
		// Every pose waited for its slot (compute < period), none was late.
		EXPECT_EQ(pacer.stats().frames, 300u);
		EXPECT_EQ(pacer.stats().late, 0u);
		EXPECT_EQ(pacer.stats().reanchors, 0u);
		EXPECT_NEAR(pacer.stats().meanPeriodNs() * 1e-6, kPeriodMs, 1.0);
		for (size_t i = 1; i < sink.at.size(); ++i)
			EXPECT_LE(std::llabs(sink.at[i] - sink.at[i - 1] - 33'333'333), 1) << i;
		// The wait is not processing: no deadline misses, `frame` is the compute.
		EXPECT_EQ(loop.counters().deadlineMisses, 0u);
		EXPECT_LE(loop.counters().frame.maxNs, 30'000'000);
	}
}

TEST(FrameLoop, PacedOutputRestartsAfterAnOverrunBurstInsteadOfBursting)
{
	SimRig r;
	ManualClock real(7'000'000'000);
	ComputingProcessor proc;
	proc.real = &real;
	proc.burstFrom = 100;
	proc.burstTo = 110;
	proc.burstNs = 50'000'000; // 10 frames of 50 ms: 167 ms behind at the end
	RealTimeSink sink;
	sink.real = &real;
	hal::PoseSink *sinks[1] = { &sink };
	Pacer pacer;
	ASSERT_TRUE(pacer.init(real, 2 * 33'333'333));
	FrameLoop loop;
	ASSERT_TRUE(loop.init(r.world.trigger(), r.cams.data(), r.n, r.world.clock(), real, proc, sinks, 1));
	loop.setPacer(&pacer);
	for (int i = 0; i < 300; ++i)
		ASSERT_TRUE(loop.runOnce());
	const PacerStats &st = pacer.stats();
	EXPECT_GT(st.late, 0u);
	EXPECT_GE(st.reanchors, 1u);
	EXPECT_EQ(loop.counters().deadlineMisses, 10u);
	// The schedule restarted behind the stall instead of bursting the
	// missed slots out: after the burst, one period apart again.
	for (size_t i = 120; i < sink.at.size(); ++i)
		EXPECT_LE(std::llabs(sink.at[i] - sink.at[i - 1] - 33'333'333), 1) << i;
}
