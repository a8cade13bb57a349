// SPDX-License-Identifier: Apache-2.0
// LoopRunner, the production runner, on fake devices in real time.
#include <gtest/gtest.h>

#include "pirouette/gpiod/trigger.h"

#include "fake_rig.h"
#include "loop.h"

using namespace pirouette;
using namespace pirouette::firmware;

namespace {

class CountingSink : public hal::PoseSink
{
public:
	int published = 0;
	const char *name() const override { return "count"; }
	Status publish(const hal::PoseMessage &) override { return published++, Status::ok(); }
};

// LoopRunner on fake devices in real time (GpioTrigger on a fake line, two
// cameras 0 and 2 ms after the pulse, 8 ms exposure): the trigger keeps its
// 30 Hz whatever processing takes; a processor slower than the period gets
// the newest set and the older waiting ones are dropped and counted.
struct RunResult {
	LoopCounters loop;
	RunnerCounters runner;
	uint64_t skippedSlots = 0;
	hal::PoseMessage last;
	int lent = 0;
};

RunResult runThreaded(int64_t processNs, int64_t runNs, const RealtimeSettings *rt = nullptr,
		      RealtimeReport *rtReport = nullptr, int queueDepth = 1)
{
	test::PulseBoard board;
	test::PulseLine line(board);
	hal::MonotonicClock clock;
	gpiod::GpioTrigger trig(line, clock, gpiod::GpioTriggerOptions{});
	hal::TriggerConfig tc;
	tc.pulseWidthUs = 500;
	EXPECT_TRUE(trig.configure(tc));
	test::PulsedCamera c0(board, 0, 0), c1(board, 1, 2'000'000);
	hal::Camera *cams[2] = { &c0, &c1 };
	test::TimedProcessor proc;
	proc.costNs = processNs;
	CountingSink sink;
	hal::PoseSink *sinks[1] = { &sink };
	LoopRunner runner;
	FrameLoop loop;
	LoopConfig lc;
	lc.queueDepth = queueDepth;
	EXPECT_TRUE(loop.init(runner.edgeSource(), cams, 2, clock, clock, proc, sinks, 1, lc));
	EXPECT_TRUE(trig.start());
	EXPECT_TRUE(runner.start(loop, trig, rt, rtReport));
	common::sleepUntilMonotonicNs(common::monotonicNs() + runNs);
	runner.stop();
	RunResult r;
	r.loop = loop.counters();
	r.runner = runner.counters();
	r.skippedSlots = trig.skippedSlots();
	r.last = loop.lastPose();
	r.lent = c0.lentCount() + c1.lentCount();
	EXPECT_EQ(uint64_t(sink.published), r.loop.frames);
	return r;
}

// Trigger slots per second on the schedule: edges plus the slots the trigger
// counted as skipped (its pulse thread late on a loaded machine), over the
// span of the edges. Load moves slots from edges to skips, not this rate.
double scheduleRateHz(const RunResult &r)
{
	const RunnerCounters &c = r.runner;
	return c.edges > 1 && c.lastEdgeNs > c.firstEdgeNs
		       ? double(c.edges - 1 + r.skippedSlots) * 1e9 / double(c.lastEdgeNs - c.firstEdgeNs)
		       : 0.0;
}

} // namespace

TEST(LoopRunner, SlowProcessingDropsTheOldestWaitingSetAndKeepsTheTriggerCadence)
{
	const RunResult r = runThreaded(40'000'000, 1'500'000'000);
	EXPECT_NEAR(scheduleRateHz(r), 30.0, 1.5);
	EXPECT_GE(r.runner.edges + r.skippedSlots, 40u) << "1.5 s of 30 Hz slots, each an edge or a counted skip";
	// 40 ms per set at 30 sets/s: about one set in six is dropped.
	EXPECT_GT(r.loop.droppedSets, 0u);
	EXPECT_GT(r.loop.frames, 0u);
	EXPECT_EQ(r.loop.sets, r.loop.frames + r.loop.droppedSets + r.runner.leftAtStop)
		<< "every acquired set is processed, dropped or left in the queue at stop";
	EXPECT_EQ(r.lent, 0) << "every frame went back to its camera";
	// True times: the pose's mid-exposure is the cameras' (4 and 6 ms after
	// the pulse), not the edge.
	const int64_t mid = r.last.exposureMidNs - r.last.triggerNs;
	EXPECT_GT(mid, 4'000'000);
	EXPECT_LE(mid, 5'000'000);
	EXPECT_GT(r.last.publishNs - r.last.triggerNs, 40'000'000);
}

TEST(LoopRunner, ProcessingWithinThePeriodDropsNothing)
{
	// 10 ms of a 33.3 ms period, and a queue of 4 sets: a set is dropped only
	// if the processing thread gets no CPU for more than four periods, which
	// a sanitizer build on a loaded machine does not reach (with a queue of 1,
	// one period of starvation dropped a set there).
	const RunResult r = runThreaded(10'000'000, 1'000'000'000, nullptr, nullptr, 4);
	EXPECT_NEAR(scheduleRateHz(r), 30.0, 1.5);
	EXPECT_EQ(r.loop.droppedSets, 0u);
	EXPECT_EQ(r.loop.sets, r.loop.frames + r.runner.leftAtStop);
	EXPECT_GE(r.loop.frames + r.runner.leftAtStop + r.skippedSlots, 25u);
	EXPECT_EQ(r.lent, 0);
}

// Real-time setup: every step is reported; one the system refuses (a CPU
// that does not exist) is a warning and the run goes on. (Priorities stay 0
// here: the test must not put SCHED_FIFO threads on a shared machine.)
TEST(LoopRunner, RealtimeStepsAreReportedAndARefusedOneIsAWarning)
{
	RealtimeSettings rt;
	rt.enabled = true;
	rt.trigger = { 0, 0 };
	rt.acquire = { 0, 1023 }; // no such CPU: refused
	rt.process = { 0, -1 };
	rt.prefaultStackBytes = 64 * 1024;
	RealtimeReport rep;
	const RunResult r = runThreaded(10'000'000, 300'000'000, &rt, &rep);
	EXPECT_GT(r.loop.frames, 3u) << "the run goes on";
	const std::vector<RealtimeStep> steps = rep.steps();
	int pinned = 0, refused = 0, stacks = 0;
	for (const RealtimeStep &st : steps) {
		if (st.what == "trigger thread: CPU 0")
			pinned += st.ok;
		if (st.what == "acquire thread: CPU 1023") {
			refused += !st.ok;
			EXPECT_FALSE(st.detail.empty());
		}
		if (st.what.find("stack") != std::string::npos && st.ok && st.detail == "64 KiB pre-faulted")
			stacks++;
	}
	EXPECT_EQ(pinned, 1);
	EXPECT_EQ(refused, 1);
	EXPECT_EQ(stacks, 3);
	EXPECT_EQ(rep.failed(), 1u);
	EXPECT_EQ(steps.size(), 5u); // 2 CPU pinnings + 3 stacks
}
