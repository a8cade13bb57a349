// SPDX-License-Identifier: Apache-2.0
#include <cerrno>
#include <deque>

#include <gtest/gtest.h>

#include "pirouette/frameset/assembler.h"

#include "manual_clock.h"

namespace pirouette::frameset {
namespace {

using hal::test::ManualClock;

// Hand fakes: a scripted trigger and cameras whose frames "arrive" at given
// clock times; waiting advances the manual clock like real time would.
class ScriptedTrigger : public hal::Trigger
{
public:
	explicit ScriptedTrigger(ManualClock &c) : clock(c) {}
	Status configure(const hal::TriggerConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override { return Status::ok(); }
	Status waitEdge(hal::TriggerEdge &out, int64_t timeoutNs) override
	{
		if (edges.empty() || edges.front().timestampNs > clock.nowNs() + timeoutNs) {
			clock.advance(timeoutNs);
			return Status::error(-EAGAIN, "no edge");
		}
		out = edges.front();
		edges.pop_front();
		clock.sleepUntilNs(out.timestampNs);
		return Status::ok();
	}
	ManualClock &clock;
	std::deque<hal::TriggerEdge> edges;
};

class ScriptedCamera : public hal::Camera
{
public:
	struct Arrival {
		int64_t atNs;       // when the frame becomes available
		int64_t exposureNs; // its mid-exposure stamp
		int err = 0;        // or an error returned at that time
	};
	ScriptedCamera(ManualClock &c, uint32_t idx) : clock(c), index(idx) {}
	const char *name() const override { return "scripted"; }
	hal::CameraState state() const override { return hal::CameraState::Streaming; }
	Status configure(const hal::CameraConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override { return Status::ok(); }
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override
	{
		++dequeues;
		if (arrivals.empty() || arrivals.front().atNs > clock.nowNs() + timeoutNs) {
			clock.advance(timeoutNs);
			return Status::error(-EAGAIN, "timeout");
		}
		Arrival a = arrivals.front();
		arrivals.pop_front();
		clock.sleepUntilNs(a.atNs);
		if (a.err)
			return Status::error(a.err, "scripted error");
		out = hal::FrameBuffer{};
		out.camera = index;
		out.sequence = seq++;
		out.bufferIndex = static_cast<uint32_t>(out.sequence % 4);
		out.exposureMidNs = a.exposureNs;
		++lent;
		return Status::ok();
	}
	Status release(const hal::FrameBuffer &) override
	{
		--lent;
		++released;
		return Status::ok();
	}
	ManualClock &clock;
	uint32_t index;
	std::deque<Arrival> arrivals;
	uint64_t seq = 0;
	int lent = 0, released = 0, dequeues = 0;
};

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 2'000 * kMs;

class FrameSetTest : public ::testing::Test
{
protected:
	FrameSetTest() : trigger(clock), c0(clock, 0), c1(clock, 1), c2(clock, 2)
	{
		opts.setTimeoutNs = 20 * kMs;
		opts.matchLateNs = 15 * kMs;
		cams[0] = &c0;
		cams[1] = &c1;
		cams[2] = &c2;
	}
	// Edge k at kT0 + k*33ms; each camera's frame of edge k exposes 3 ms after
	// the edge and arrives after `delay`.
	void edge(uint64_t seq) { trigger.edges.push_back({ seq, kT0 + static_cast<int64_t>(seq) * 33 * kMs }); }
	void frame(ScriptedCamera &c, uint64_t seq, int64_t delay)
	{
		int64_t e = kT0 + static_cast<int64_t>(seq) * 33 * kMs;
		c.arrivals.push_back({ e + delay, e + 3 * kMs });
	}

	ManualClock clock{ kT0 - 10 * kMs };
	ScriptedTrigger trigger;
	ScriptedCamera c0, c1, c2;
	hal::Camera *cams[3];
	FrameSetOptions opts;
	FrameSetAssembler fs;
};

TEST_F(FrameSetTest, InitChecksCapacity)
{
	hal::Camera *many[kMaxCameras + 1];
	for (auto &c : many)
		c = &c0;
	EXPECT_EQ(fs.init(trigger, many, kMaxCameras + 1, clock, opts).code(), -EINVAL);
	EXPECT_EQ(fs.init(trigger, many, 0, clock, opts).code(), -EINVAL);
	hal::Camera *withNull[2] = { &c0, nullptr };
	EXPECT_EQ(fs.init(trigger, withNull, 2, clock, opts).code(), -EINVAL);
	FrameSet set;
	EXPECT_EQ(fs.next(set).code(), -EBUSY) << "not initialised";
	EXPECT_TRUE(fs.init(trigger, many, kMaxCameras, clock, opts));
}

TEST_F(FrameSetTest, CompleteSets)
{
	ASSERT_TRUE(fs.init(trigger, cams, 3, clock, opts));
	for (uint64_t k = 0; k < 5; ++k) {
		edge(k);
		frame(c0, k, 8 * kMs);
		frame(c1, k, 9 * kMs);
		frame(c2, k, 7 * kMs);
	}
	for (uint64_t k = 0; k < 5; ++k) {
		FrameSet set;
		ASSERT_TRUE(fs.next(set));
		EXPECT_EQ(set.triggerSeq, k);
		EXPECT_FALSE(set.partial);
		EXPECT_EQ(set.presentCount(), 3u);
		for (uint32_t i = 0; i < 3; ++i) {
			EXPECT_EQ(set.frames[i].camera, i);
			EXPECT_EQ(set.frames[i].triggerSeq, k);
		}
		EXPECT_EQ(set.completeNs, set.triggerNs + 9 * kMs);
		FrameSet again;
		EXPECT_EQ(fs.next(again).code(), -ENOBUFS) << "must release first";
		ASSERT_TRUE(fs.release(set));
	}
	EXPECT_EQ(c0.lent + c1.lent + c2.lent, 0);
	EXPECT_EQ(fs.stats().sets, 5u);
	EXPECT_EQ(fs.stats().partialSets, 0u);
}

TEST_F(FrameSetTest, MissingCameraGivesPartialSetWithinTheTimeout)
{
	ASSERT_TRUE(fs.init(trigger, cams, 3, clock, opts));
	edge(0);
	frame(c0, 0, 5 * kMs);
	frame(c2, 0, 6 * kMs); // c1 never delivers
	FrameSet set;
	ASSERT_TRUE(fs.next(set));
	EXPECT_TRUE(set.partial);
	EXPECT_TRUE(set.has(0));
	EXPECT_FALSE(set.has(1));
	EXPECT_TRUE(set.has(2));
	EXPECT_LE(set.completeNs, set.triggerNs + opts.setTimeoutNs) << "never past the set deadline";
	EXPECT_EQ(fs.stats().missing[1], 1u);
	EXPECT_EQ(fs.stats().partialSets, 1u);
	ASSERT_TRUE(fs.release(set));
	EXPECT_EQ(c0.released + c2.released, 2);
}

TEST_F(FrameSetTest, LateFrameIsDroppedFromTheNextSet)
{
	ASSERT_TRUE(fs.init(trigger, cams, 2, clock, opts));
	edge(0);
	edge(1);
	frame(c0, 0, 5 * kMs);
	frame(c1, 0, 30 * kMs); // after set 0's 20 ms deadline
	frame(c0, 1, 5 * kMs);
	frame(c1, 1, 6 * kMs);
	FrameSet set;
	ASSERT_TRUE(fs.next(set));
	EXPECT_TRUE(set.partial);
	EXPECT_FALSE(set.has(1));
	ASSERT_TRUE(fs.release(set));
	ASSERT_TRUE(fs.next(set));
	EXPECT_FALSE(set.partial) << "the stale frame of edge 0 is skipped";
	EXPECT_EQ(set.frames[1].exposureMidNs, kT0 + 36 * kMs);
	EXPECT_EQ(fs.stats().staleFrames, 1u);
	EXPECT_EQ(fs.stats().stale[1], 1u) << "counted on the camera that was late";
	EXPECT_EQ(fs.stats().stale[0], 0u);
	ASSERT_TRUE(fs.release(set));
	EXPECT_EQ(c1.lent, 0);
}

TEST_F(FrameSetTest, FrameOfALaterEdgeIsHeldForItsSet)
{
	ASSERT_TRUE(fs.init(trigger, cams, 2, clock, opts));
	// The trigger misses reporting edge 1 but the cameras saw it; edge 2 is
	// reported. Camera 1 missed edge 0 and delivers edge 1's frame early.
	edge(0);
	frame(c0, 0, 5 * kMs);
	c1.arrivals.push_back({ kT0 + 10 * kMs, kT0 + 33 * kMs + 3 * kMs });
	FrameSet set;
	ASSERT_TRUE(fs.next(set));
	EXPECT_FALSE(set.has(1));
	EXPECT_EQ(fs.stats().heldFrames, 1u);
	ASSERT_TRUE(fs.release(set));
	EXPECT_EQ(c1.lent, 1) << "held, not released";
	trigger.edges.push_back({ 1, kT0 + 33 * kMs });
	frame(c0, 1, 5 * kMs);
	ASSERT_TRUE(fs.next(set));
	EXPECT_FALSE(set.partial);
	EXPECT_EQ(set.frames[1].triggerSeq, 1u);
	ASSERT_TRUE(fs.release(set));
	EXPECT_EQ(c1.lent, 0);
}

TEST_F(FrameSetTest, CameraErrorsAndTriggerTimeoutsAreCounted)
{
	ASSERT_TRUE(fs.init(trigger, cams, 2, clock, opts));
	FrameSet set;
	EXPECT_EQ(fs.next(set).code(), -EAGAIN) << "no edge";
	EXPECT_EQ(fs.stats().edgeTimeouts, 1u);
	EXPECT_EQ(fs.release(set).code(), -EINVAL);

	edge(0);
	frame(c0, 0, 4 * kMs);
	c1.arrivals.push_back({ kT0 + 1 * kMs, 0, ENODEV });
	ASSERT_TRUE(fs.next(set));
	EXPECT_TRUE(set.partial);
	EXPECT_TRUE(set.has(0));
	EXPECT_EQ(fs.stats().errors[1], 1u);
	ASSERT_TRUE(fs.release(set));

	edge(3); // edges 1 and 2 missed
	frame(c0, 3, 4 * kMs);
	frame(c1, 3, 4 * kMs);
	ASSERT_TRUE(fs.next(set));
	EXPECT_EQ(fs.stats().triggerGaps, 2u);
	ASSERT_TRUE(fs.release(set));
}

TEST_F(FrameSetTest, LateWakeUpStillDrainsReadyFrames)
{
	ASSERT_TRUE(fs.init(trigger, cams, 2, clock, opts));
	edge(0);
	frame(c0, 0, 1 * kMs);
	frame(c1, 0, 2 * kMs);
	clock.advance(40 * kMs); // the loop was busy: past the set deadline
	FrameSet set;
	ASSERT_TRUE(fs.next(set));
	EXPECT_FALSE(set.partial) << "frames already there are still taken";
	ASSERT_TRUE(fs.release(set));
}

TEST_F(FrameSetTest, MatchByTimeOffTakesWhateverComes)
{
	opts.matchByTime = false;
	ASSERT_TRUE(fs.init(trigger, cams, 1, clock, opts));
	edge(0);
	c0.arrivals.push_back({ kT0 + 1 * kMs, 12345 }); // unrelated time base
	FrameSet set;
	ASSERT_TRUE(fs.next(set));
	EXPECT_TRUE(set.has(0));
	ASSERT_TRUE(fs.release(set));
}

} // namespace
} // namespace pirouette::frameset
