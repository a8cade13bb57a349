// SPDX-License-Identifier: Apache-2.0
#include <cerrno>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/gpiod/trigger.h"

#include "manual_clock.h"

namespace pirouette::gpiod {
namespace {

using hal::test::ManualClock;
using Mode = hal::TriggerConfig::Mode;

// A fake GPIO chip behind the wrapper seam: "gpiochip0" with 32 lines; the
// output line's level changes are recorded with the clock time; input edges
// are scripted with kernel timestamps and "arrive" when the clock gets there.
class FakeChipLine : public GpioLine
{
public:
	explicit FakeChipLine(ManualClock &c) : clock(c) {}
	int requestOutput(const char *chip, unsigned offset, bool low, int initial) override
	{
		int r = check(chip, offset);
		if (r < 0)
			return r;
		output = true;
		activeLow = low;
		level = initial;
		requested = true;
		return 0;
	}
	int requestEdges(const char *chip, unsigned offset, bool low) override
	{
		int r = check(chip, offset);
		if (r < 0)
			return r;
		output = false;
		activeLow = low;
		requested = true;
		return 0;
	}
	int setValue(int v) override
	{
		if (!requested)
			return -EBADF;
		if (gone)
			return -ENODEV;
		level = v;
		changes.push_back({ clock.nowNs(), v });
		return 0;
	}
	int waitEdge(int64_t timeoutNs) override
	{
		if (gone)
			return -ENODEV;
		if (edges.empty() || edges.front() > clock.nowNs() + timeoutNs) {
			clock.advance(timeoutNs);
			return 0;
		}
		clock.sleepUntilNs(edges.front() + 50'000); // the wake-up is later than the edge
		return 1;
	}
	int readEdge(Edge &out) override
	{
		if (edges.empty())
			return -EAGAIN;
		out.timestampNs = edges.front();
		out.rising = true;
		edges.pop_front();
		return 0;
	}
	void release() override
	{
		requested = false;
		++releases;
	}
	int check(const char *chip, unsigned offset)
	{
		++requests;
		if (gone || std::string(chip) != "gpiochip0")
			return -ENODEV;
		if (offset >= 32)
			return -EINVAL;
		if (offset == busyLine)
			return -EBUSY;
		return 0;
	}

	struct Change {
		int64_t t;
		int v;
	};
	ManualClock &clock;
	bool requested = false, output = false, activeLow = false, gone = false;
	int level = -1, requests = 0, releases = 0;
	unsigned busyLine = 31;
	std::vector<Change> changes;
	std::deque<int64_t> edges;
};

constexpr int64_t kMs = 1'000'000;

hal::TriggerConfig outputConfig()
{
	hal::TriggerConfig c;
	c.mode = Mode::Output;
	c.rateNum = 30;
	c.rateDen = 1;
	c.pulseWidthUs = 500;
	c.activeHigh = true;
	return c;
}

TEST(GpioTrigger, ConfigureValidatesAndRequests)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTriggerOptions opt;
	opt.line = 17;
	GpioTrigger trig(line, clock, opt);
	hal::TriggerEdge e;
	EXPECT_EQ(trig.waitEdge(e, 0).code(), -EBUSY);
	EXPECT_EQ(trig.start().code(), -EBUSY);
	hal::TriggerConfig c = outputConfig();
	c.rateNum = 0;
	EXPECT_EQ(trig.configure(c).code(), -EINVAL);
	c = outputConfig();
	c.pulseWidthUs = 40'000; // longer than 1/30 s
	EXPECT_EQ(trig.configure(c).code(), -EINVAL);
	c = outputConfig();
	c.activeHigh = false;
	ASSERT_TRUE(trig.configure(c));
	EXPECT_TRUE(line.output);
	EXPECT_TRUE(line.activeLow);
	EXPECT_EQ(line.level, 0) << "starts inactive";
	EXPECT_EQ(trig.state(), GpioTrigger::State::Configured);

	opt.line = 31;
	GpioTrigger busy(line, clock, opt);
	EXPECT_EQ(busy.configure(outputConfig()).code(), -EBUSY);
	std::strcpy(opt.chip, "gpiochip7");
	GpioTrigger missing(line, clock, opt);
	EXPECT_EQ(missing.configure(outputConfig()).code(), -ENODEV);
	EXPECT_EQ(missing.state(), GpioTrigger::State::Closed);
}

TEST(GpioTrigger, PulseTrainAtRateWithWidthAndNoDrift)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTrigger trig(line, clock, GpioTriggerOptions{});
	hal::TriggerConfig c = outputConfig();
	c.rateNum = 30000; // 29.97 Hz (NTSC-style fraction): exercises the exact schedule
	c.rateDen = 1001;
	ASSERT_TRUE(trig.configure(c));
	int64_t t0 = clock.nowNs();
	ASSERT_TRUE(trig.start());
	const int n = 3000; // 100 s of rig time
	for (int k = 0; k < n; ++k) {
		hal::TriggerEdge e;
		ASSERT_TRUE(trig.waitEdge(e, 100 * kMs)) << k;
		EXPECT_EQ(e.seq, static_cast<uint64_t>(k));
		int64_t want = t0 + static_cast<int64_t>(k) * 1001 * 1'000'000'000 / 30000;
		ASSERT_EQ(e.timestampNs, want) << k;
		clock.advance(5 * kMs); // the frame loop's work
	}
	ASSERT_EQ(line.changes.size(), 2u * n);
	for (int k = 0; k < n; ++k) {
		EXPECT_EQ(line.changes[2 * k].v, 1);
		EXPECT_EQ(line.changes[2 * k + 1].v, 0);
		EXPECT_EQ(line.changes[2 * k + 1].t - line.changes[2 * k].t, 500'000) << "pulse width";
	}
	EXPECT_EQ(trig.stats().pulses, static_cast<uint64_t>(n));
	EXPECT_EQ(trig.stats().skippedSlots, 0u);
	ASSERT_TRUE(trig.stop());
	EXPECT_EQ(line.level, 0);
}

TEST(GpioTrigger, LateLoopSkipsSlotsInsteadOfBursting)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTrigger trig(line, clock, GpioTriggerOptions{});
	ASSERT_TRUE(trig.configure(outputConfig()));
	int64_t t0 = clock.nowNs();
	ASSERT_TRUE(trig.start());
	hal::TriggerEdge e;
	ASSERT_TRUE(trig.waitEdge(e, 0));
	clock.advance(110 * kMs); // stalled past slots 1..3
	ASSERT_TRUE(trig.waitEdge(e, 100 * kMs));
	EXPECT_EQ(e.seq, 1u) << "seq counts fired pulses";
	EXPECT_EQ(e.timestampNs, t0 + 4 * 1'000'000'000LL / 30) << "next slot still ahead";
	EXPECT_EQ(trig.stats().skippedSlots, 3u);
}

TEST(GpioTrigger, FirstWaitLongAfterStartStartsTheScheduleWithoutSkips)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTrigger trig(line, clock, GpioTriggerOptions{});
	ASSERT_TRUE(trig.configure(outputConfig()));
	ASSERT_TRUE(trig.start());
	clock.advance(2000 * kMs); // the run loads its model before the first wait
	const int64_t first = clock.nowNs();
	hal::TriggerEdge e;
	ASSERT_TRUE(trig.waitEdge(e, 100 * kMs));
	EXPECT_EQ(e.timestampNs, first) << "the schedule starts at the first wait";
	ASSERT_TRUE(trig.waitEdge(e, 100 * kMs));
	EXPECT_EQ(e.timestampNs, first + 1'000'000'000LL / 30);
	EXPECT_EQ(trig.stats().skippedSlots, 0u);
}

TEST(GpioTrigger, OutputTimeoutBeforeTheNextSlot)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTrigger trig(line, clock, GpioTriggerOptions{});
	ASSERT_TRUE(trig.configure(outputConfig()));
	ASSERT_TRUE(trig.start());
	hal::TriggerEdge e;
	ASSERT_TRUE(trig.waitEdge(e, 0));
	int64_t before = clock.nowNs();
	EXPECT_EQ(trig.waitEdge(e, 10 * kMs).code(), -EAGAIN);
	EXPECT_EQ(clock.nowNs(), before + 10 * kMs) << "waited exactly the timeout";
	ASSERT_TRUE(trig.waitEdge(e, 30 * kMs));
	EXPECT_EQ(e.seq, 1u);
}

TEST(GpioTrigger, ExternalEdgesUseKernelTimestampsAndShowGaps)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTrigger trig(line, clock, GpioTriggerOptions{});
	hal::TriggerConfig c;
	c.mode = Mode::External;
	c.rateNum = 60;
	c.activeHigh = false; // master pulls the line low
	ASSERT_TRUE(trig.configure(c));
	EXPECT_FALSE(line.output);
	EXPECT_TRUE(line.activeLow);
	ASSERT_TRUE(trig.start());
	int64_t base = clock.nowNs() + 3 * kMs;
	const int64_t p = 1'000'000'000LL / 60;
	for (int k : { 0, 1, 2, 5, 6 })                                // edges 3 and 4 lost
		line.edges.push_back(base + k * p + (k % 2) * 20'000); // some jitter
	std::vector<hal::TriggerEdge> got;
	hal::TriggerEdge e;
	while (trig.waitEdge(e, 50 * kMs))
		got.push_back(e);
	ASSERT_EQ(got.size(), 5u);
	EXPECT_EQ(got[0].timestampNs, base) << "the kernel timestamp, not the wake-up time";
	EXPECT_EQ(got[2].seq, 2u);
	EXPECT_EQ(got[3].seq, 5u) << "missed edges show as a jump";
	EXPECT_EQ(got[4].seq, 6u);
	EXPECT_EQ(trig.stats().missedEdges, 2u);
	EXPECT_EQ(trig.stats().timeouts, 1u);
}

TEST(GpioTrigger, LostLineRecoversByItself)
{
	ManualClock clock;
	FakeChipLine line(clock);
	GpioTriggerOptions opt;
	opt.reopenIntervalNs = 500 * kMs;
	GpioTrigger trig(line, clock, opt);
	ASSERT_TRUE(trig.configure(outputConfig()));
	ASSERT_TRUE(trig.start());
	hal::TriggerEdge e;
	ASSERT_TRUE(trig.waitEdge(e, 100 * kMs));
	line.gone = true;
	EXPECT_EQ(trig.waitEdge(e, 100 * kMs).code(), -ENODEV);
	EXPECT_EQ(trig.state(), GpioTrigger::State::Recovering);
	EXPECT_EQ(trig.waitEdge(e, 100 * kMs).code(), -ENODEV) << "not before the interval";
	clock.advance(600 * kMs);
	EXPECT_EQ(trig.waitEdge(e, 100 * kMs).code(), -ENODEV) << "still gone";
	line.gone = false;
	clock.advance(600 * kMs);
	ASSERT_TRUE(trig.waitEdge(e, 100 * kMs));
	EXPECT_EQ(e.seq, 1u) << "sequence continues";
	EXPECT_EQ(trig.state(), GpioTrigger::State::Streaming);
	EXPECT_EQ(trig.stats().lineErrors, 1u);
}

TEST(GpioTrigger, RealChipAbsentIsAClearError)
{
	// This host has no GPIO chips: libgpiod must fail cleanly.
	GpiodV1Line real;
	EXPECT_LT(real.requestOutput("pirouette-no-such-chip", 0, false, 0), 0);
	EXPECT_EQ(real.setValue(1), -EBADF);
}

} // namespace
} // namespace pirouette::gpiod
