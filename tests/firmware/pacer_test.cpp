// SPDX-License-Identifier: Apache-2.0
// Paced output: poses leave at the rig's frame rate, whatever the compute
// time per frame. Measured on a virtual "real" clock (deterministic: compute
// time and sleep overshoot are simulated) and on CLOCK_MONOTONIC.
#include "pacer.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/replay/replay.h"

namespace pirouette::firmware {
namespace {

constexpr int64_t kPeriod = 33'333'333; // 30 Hz
constexpr int64_t kStream0 = 1'000'000'000;

// Real time as the pacer sees it: the loop's work advances it, sleeps wake
// up to `overshoot` late (scheduler latency).
class VirtualRealClock : public hal::Clock
{
public:
	explicit VirtualRealClock(uint32_t seed) : rng_(seed) {}
	int64_t nowNs() const override { return t_; }
	void sleepUntilNs(int64_t t) override
	{
		if (t > t_)
			t_ = t + std::uniform_int_distribution<int64_t>(0, overshootNs)(rng_);
	}
	void work(int64_t ns) { t_ += ns; }
	int64_t overshootNs = 500'000;

private:
	int64_t t_ = 5'000'000'000;
	std::mt19937 rng_;
};

struct Intervals {
	double meanNs = 0, maxAbsDevNs = 0;
	int within1ms = 0, n = 0;
};

Intervals measure(const std::vector<int64_t> &t)
{
	Intervals r;
	r.n = int(t.size()) - 1;
	r.meanNs = double(t.back() - t.front()) / r.n;
	for (size_t i = 1; i < t.size(); ++i) {
		const double dev = std::abs(double(t[i] - t[i - 1]) - double(kPeriod));
		r.maxAbsDevNs = std::max(r.maxAbsDevNs, dev);
		r.within1ms += dev <= 1e6;
	}
	return r;
}

// The loop as the sim board runs it: compute (render + track, 2..30 ms),
// then pace to the frame's exposure time, then publish (stamped here).
std::vector<int64_t> run(VirtualRealClock &clock, Pacer *pacer, int frames, uint32_t seed)
{
	std::mt19937 rng(seed);
	std::uniform_int_distribution<int64_t> compute(2'000'000, 30'000'000);
	std::vector<int64_t> published;
	for (int k = 0; k < frames; ++k) {
		clock.work(compute(rng));
		if (pacer)
			pacer->pace(kStream0 + k * kPeriod);
		published.push_back(clock.nowNs());
	}
	return published;
}

TEST(Pacer, HoldsTheFramePeriodOnAVirtualClock)
{
	VirtualRealClock clock(1);
	Pacer pacer;
	ASSERT_TRUE(pacer.init(clock, 2 * kPeriod));
	const Intervals paced = measure(run(clock, &pacer, 900, 2));
	VirtualRealClock free(1);
	const Intervals unpaced = measure(run(free, nullptr, 900, 2));
	std::printf("900 frames at 30 Hz, compute 2..30 ms, wake-up 0..0.5 ms late: paced mean interval %.3f ms "
		    "(%d/%d within 1 ms of 33.333, worst %.3f ms off), unpaced %.3f ms\n",
		    paced.meanNs * 1e-6, paced.within1ms, paced.n, paced.maxAbsDevNs * 1e-6, unpaced.meanNs * 1e-6);
	EXPECT_LT(std::abs(paced.meanNs - double(kPeriod)), 1e6) << "mean within 1 ms of the period";
	EXPECT_EQ(paced.within1ms, paced.n) << "every interval within the wake-up jitter";
	EXPECT_GT(std::abs(unpaced.meanNs - double(kPeriod)), 1e6) << "without pacing the stream runs at compute speed";
	EXPECT_EQ(pacer.stats().frames, 900u);
	EXPECT_EQ(pacer.stats().waited, 899u);
	EXPECT_EQ(pacer.stats().reanchors, 0u);
}

TEST(Pacer, AStallRestartsTheScheduleWithoutABurst)
{
	VirtualRealClock clock(3);
	clock.overshootNs = 0;
	Pacer pacer;
	ASSERT_TRUE(pacer.init(clock, 2 * kPeriod));
	std::vector<int64_t> t;
	for (int k = 0; k < 60; ++k) {
		clock.work(k == 30 ? 200'000'000 : 5'000'000); // a 200 ms stall at frame 30
		pacer.pace(kStream0 + k * kPeriod);
		t.push_back(clock.nowNs());
	}
	EXPECT_EQ(pacer.stats().reanchors, 1u);
	for (size_t i = 1; i < t.size(); ++i) {
		if (i != 30) {
			EXPECT_EQ(t[i] - t[i - 1], kPeriod) << "frame " << i << ": no catch-up burst after the stall";
		}
	}
	// A late frame inside the lag bound keeps the schedule (the next one
	// catches up), and stream time going back (a new recording) restarts.
	clock.work(50'000'000);
	pacer.pace(kStream0 + 60 * kPeriod);
	EXPECT_EQ(pacer.stats().late, 1u);
	EXPECT_GT(pacer.stats().maxLateNs, 10'000'000);
	pacer.pace(kStream0);
	EXPECT_EQ(pacer.stats().reanchors, 2u);
	EXPECT_FALSE(Pacer().init(clock, 0));
}

TEST(Pacer, HoldsTheFramePeriodOnTheMonotonicClock)
{
	replay::MonotonicClock mono;
	Pacer pacer;
	ASSERT_TRUE(pacer.init(mono, 2 * kPeriod));
	std::vector<int64_t> t;
	for (int k = 0; k < 31; ++k) { // 1 s
		pacer.pace(kStream0 + k * kPeriod);
		t.push_back(mono.nowNs());
	}
	const Intervals r = measure(t);
	std::printf("CLOCK_MONOTONIC, 30 intervals: mean %.4f ms, worst %.3f ms off the period\n", r.meanNs * 1e-6,
		    r.maxAbsDevNs * 1e-6);
	EXPECT_LT(std::abs(r.meanNs - double(kPeriod)), 1e6);
}

} // namespace
} // namespace pirouette::firmware
