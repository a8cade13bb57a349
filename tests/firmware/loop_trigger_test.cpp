// SPDX-License-Identifier: Apache-2.0
// Trigger loss in the frame loop: a GPIO trigger whose line goes away for 5 s
// (virtual time) must block out its timeouts instead of spinning, show "no
// trigger" while it lasts, count one outage and recover when edges return;
// a trigger backend that fails at once is waited out by the loop itself.
#include <cerrno>
#include <cstring>

#include <gtest/gtest.h>

#include "pirouette/gpiod/trigger.h"

#include "../hal/v4l2/manual_clock.h"
#include "loop.h"

using namespace pirouette;
using namespace pirouette::firmware;
using hal::test::ManualClock;

namespace {

constexpr int64_t kMs = 1'000'000;

// A GPIO output line that can be unplugged (every call -> -ENODEV).
class UnpluggableLine : public gpiod::GpioLine
{
public:
	bool gone = false;
	int requests = 0, sets = 0;
	int requestOutput(const char *, unsigned, bool, int) override { return ++requests, gone ? -ENODEV : 0; }
	int requestEdges(const char *, unsigned, bool) override { return ++requests, gone ? -ENODEV : 0; }
	int setValue(int) override { return ++sets, gone ? -ENODEV : 0; }
	int waitEdge(int64_t) override { return gone ? -ENODEV : 0; }
	int readEdge(Edge &) override { return -EAGAIN; }
	void release() override {}
};

// One camera lending the same small RGB frame for every set.
class StillCamera : public hal::Camera
{
public:
	uint8_t pixels[4 * 3 * 3] = {};
	int lent = 0;
	const char *name() const override { return "still"; }
	hal::CameraState state() const override { return hal::CameraState::Streaming; }
	Status configure(const hal::CameraConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override { return Status::ok(); }
	Status dequeue(hal::FrameBuffer &out, int64_t) override
	{
		out = {};
		out.data = pixels;
		out.bytes = sizeof(pixels);
		out.width = 4;
		out.height = 3;
		out.stride = 12;
		lent++;
		return Status::ok();
	}
	Status release(const hal::FrameBuffer &) override { return lent--, Status::ok(); }
};

class NullProcessor : public FrameProcessor
{
public:
	int calls = 0;
	Status process(const FrameInput &, hal::PoseMessage &out, StageTimes &) override
	{
		calls++;
		out.status = hal::kPoseTracking;
		return Status::ok();
	}
};

// A trigger whose every wait fails at once (a backend in a bad state).
class BrokenTrigger : public hal::Trigger
{
public:
	Status configure(const hal::TriggerConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override { return Status::ok(); }
	Status waitEdge(hal::TriggerEdge &, int64_t) override { return Status::error(-EBUSY, "broken"); }
};

LoopConfig quietLoopConfig()
{
	LoopConfig lc;
	lc.frameSet.matchByTime = false;
	lc.frameSet.edgeTimeoutNs = 100 * kMs;
	lc.triggerLossNs = 1000 * kMs;
	return lc;
}

} // namespace

TEST(FrameLoopTrigger, FiveSecondLineLossBlocksCountsOneOutageAndRecovers)
{
	ManualClock clock;
	UnpluggableLine line;
	gpiod::GpioTriggerOptions go;
	go.reopenIntervalNs = 500 * kMs;
	gpiod::GpioTrigger trig(line, clock, go);
	hal::TriggerConfig tc;
	ASSERT_TRUE(trig.configure(tc));
	ASSERT_TRUE(trig.start());
	StillCamera cam;
	hal::Camera *cams[1] = { &cam };
	NullProcessor proc;
	FrameLoop loop;
	ASSERT_TRUE(loop.init(trig, cams, 1, clock, clock, proc, nullptr, 0, quietLoopConfig()));
	for (int i = 0; i < 10; ++i)
		ASSERT_TRUE(loop.runOnce());
	EXPECT_FALSE(loop.triggerLost());

	line.gone = true;
	const int64_t outageStart = clock.nowNs();
	int iterations = 0;
	bool lostSeen = false;
	while (clock.nowNs() - outageStart < 5000 * kMs) {
		EXPECT_FALSE(loop.runOnce());
		iterations++;
		lostSeen = lostSeen || loop.triggerLost();
		ASSERT_LT(iterations, 1000) << "the loop spins through the outage";
	}
	// 5 s at one wait of at least the 100 ms edge timeout each (the first
	// failure returns at once, then every call sleeps): about 50 iterations.
	EXPECT_LE(iterations, 52);
	EXPECT_GE(iterations, 45);
	EXPECT_TRUE(lostSeen);
	EXPECT_TRUE(loop.triggerLost());
	EXPECT_GE(loop.noTriggerForNs(), 5000 * kMs);
	EXPECT_LE(line.requests, 1 + 5000 / 500 + 1) << "re-requested once per reopen interval";
	EXPECT_EQ(loop.counters().triggerOutages, 1u);
	EXPECT_GE(loop.counters().triggerErrors, 1u);

	line.gone = false;
	int back = 0;
	for (int i = 0; i < 40 && back < 5; ++i)
		back += loop.runOnce().isOk() ? 1 : 0;
	EXPECT_EQ(back, 5) << "edges return after the line is re-requested";
	EXPECT_FALSE(loop.triggerLost());
	EXPECT_EQ(loop.counters().triggerOutages, 1u);
	EXPECT_GE(loop.counters().longestOutageNs, 5000 * kMs);
	EXPECT_EQ(proc.calls, 15);
	EXPECT_EQ(cam.lent, 0);
}

TEST(FrameLoopTrigger, TriggerFailingAtOnceIsWaitedOutByTheLoop)
{
	ManualClock clock;
	BrokenTrigger trig;
	StillCamera cam;
	hal::Camera *cams[1] = { &cam };
	NullProcessor proc;
	FrameLoop loop;
	ASSERT_TRUE(loop.init(trig, cams, 1, clock, clock, proc, nullptr, 0, quietLoopConfig()));
	const int64_t start = clock.nowNs();
	int iterations = 0;
	while (clock.nowNs() - start < 5000 * kMs && iterations < 1000) {
		EXPECT_EQ(loop.runOnce().code(), -EBUSY);
		iterations++;
	}
	EXPECT_EQ(iterations, 50);
	EXPECT_EQ(loop.counters().triggerErrors, 50u);
	EXPECT_EQ(loop.counters().triggerOutages, 1u);
	EXPECT_TRUE(loop.triggerLost());
}
