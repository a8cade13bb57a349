// SPDX-License-Identifier: Apache-2.0
#include "pirouette/hal/mocks.h"

#include <limits>

#include <gtest/gtest.h>

#include "pirouette/hal/virtual_clock.h"

using namespace pirouette;
using testing::_;
using testing::DoAll;
using testing::Return;
using testing::SetArgReferee;

TEST(HalMocks, CameraDequeueReturnsScriptedFrame)
{
	hal::MockCamera cam;
	hal::FrameBuffer f;
	f.triggerSeq = 42;
	EXPECT_CALL(cam, dequeue(_, 1000)).WillOnce(DoAll(SetArgReferee<0>(f), Return(Status::ok())));
	EXPECT_CALL(cam, release(_)).WillOnce(Return(Status::ok()));
	hal::FrameBuffer got;
	ASSERT_TRUE(cam.dequeue(got, 1000).isOk());
	EXPECT_EQ(got.triggerSeq, 42u);
	EXPECT_TRUE(cam.release(got).isOk());
}

TEST(HalMocks, TriggerTimeoutAndPoseSink)
{
	hal::MockTrigger trig;
	EXPECT_CALL(trig, waitEdge(_, _)).WillOnce(Return(Status::error(-EAGAIN, "timeout")));
	hal::TriggerEdge e;
	EXPECT_EQ(trig.waitEdge(e, 5).code(), -EAGAIN);

	hal::MockPoseSink sink;
	EXPECT_CALL(sink, publish(testing::Field(&hal::PoseMessage::frameSeq, 7u))).WillOnce(Return(Status::ok()));
	hal::PoseMessage m;
	m.frameSeq = 7;
	EXPECT_TRUE(sink.publish(m).isOk());
}

TEST(HalMocks, ClockMockAndFakeClock)
{
	hal::MockClock mc;
	EXPECT_CALL(mc, nowNs()).WillOnce(Return(5)).WillOnce(Return(9));
	EXPECT_EQ(mc.nowNs(), 5);
	EXPECT_EQ(mc.nowNs(), 9);

	hal::FakeClock fc(100);
	fc.sleepUntilNs(50); // never backwards
	EXPECT_EQ(fc.nowNs(), 100);
	fc.sleepUntilNs(250);
	EXPECT_EQ(fc.nowNs(), 250);
	fc.advance(10);
	EXPECT_EQ(fc.nowNs(), 260);
}

// The virtual backends' timed wait (hal/virtual_clock.h): a deadline never
// overflows, a wait to an event past the deadline sleeps to the deadline and
// times out, and a listener hears every move of time.
TEST(VirtualClock, DeadlineSaturatesAndWaitsStopAtIt)
{
	hal::VirtualClock c(1'000);
	EXPECT_EQ(hal::deadlineAfter(c, -5), 1'000);
	EXPECT_EQ(hal::deadlineAfter(c, 20), 1'020);
	EXPECT_EQ(hal::deadlineAfter(c, std::numeric_limits<int64_t>::max()), std::numeric_limits<int64_t>::max());

	EXPECT_TRUE(hal::sleepTowards(c, 1'010, 1'020));
	EXPECT_EQ(c.nowNs(), 1'010);
	EXPECT_FALSE(hal::sleepTowards(c, 2'000, 1'020));
	EXPECT_EQ(c.nowNs(), 1'020);
	EXPECT_EQ(c.sleeps(), 2);

	struct Counting : hal::VirtualClock::Listener {
		int moves = 0;
		void timeMoved() override { ++moves; }
	} l;
	c.setListener(&l);
	c.advanceNs(5);
	c.sleepUntilNs(0); // into the past: time stays, the listener still hears it
	EXPECT_EQ(c.nowNs(), 1'025);
	EXPECT_EQ(l.moves, 2);
	EXPECT_EQ(c.sleeps(), 3);
}
