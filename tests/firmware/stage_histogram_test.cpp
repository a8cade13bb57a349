// SPDX-License-Identifier: Apache-2.0
// The status record's per-stage p50 / p99 (firmware/stage_histogram.h):
// bucket midpoints within 1/32 of every sample, nearest-rank percentiles
// within that of the exact ones of the sorted samples, and a period that
// sees only what was added since the previous snapshot.
#include "stage_histogram.h"

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

using pirouette::firmware::StageHistogram;

namespace {

// The report's nearest rank (roots/board.cpp summarise()).
void exact(std::vector<int64_t> v, int64_t &p50, int64_t &p99)
{
	std::sort(v.begin(), v.end());
	p50 = v[v.size() / 2];
	p99 = v[std::min(v.size() - 1, size_t(double(v.size()) * 0.99))];
}

TEST(StageHistogram, BucketMidpointIsWithinOneThirtySecondOfTheSample)
{
	int last = -1;
	for (int64_t v = 0; v < (int64_t(1) << 36); v = v < 64 ? v + 1 : v + v / 37 + 1) {
		const int b = StageHistogram::bucketOf(v);
		ASSERT_GE(b, last) << v; // monotonic
		ASSERT_LT(b, StageHistogram::kBuckets) << v;
		last = b;
		const int64_t mid = StageHistogram::valueOf(b);
		ASSERT_LE(std::abs(mid - v), v / 32 + 1) << v << " -> bucket " << b << " midpoint " << mid;
	}
	EXPECT_EQ(StageHistogram::bucketOf(-5), 0);
	EXPECT_EQ(StageHistogram::bucketOf(int64_t(1) << 40), StageHistogram::kBuckets - 1);
	EXPECT_EQ(StageHistogram::bucketOf((int64_t(1) << 36) - 1), StageHistogram::kBuckets - 1);
}

TEST(StageHistogram, PercentilesOfAPeriodMatchTheSortedSamples)
{
	std::mt19937_64 rng(7);
	// Stage-like times: mostly 2-4 ms, a tail up to 40 ms.
	std::lognormal_distribution<double> d(std::log(3e6), 0.35);
	for (int n : { 1, 2, 3, 30, 99, 100, 101, 1000 }) {
		StageHistogram h;
		StageHistogram::Snapshot s0, s1;
		h.snapshot(s0);
		std::vector<int64_t> v;
		for (int i = 0; i < n; ++i) {
			v.push_back(int64_t(d(rng)));
			h.add(v.back());
		}
		h.snapshot(s1);
		const StageHistogram::Period p = StageHistogram::period(s0, s1);
		int64_t p50, p99;
		exact(v, p50, p99);
		EXPECT_EQ(p.count, uint64_t(n));
		EXPECT_LE(std::abs(p.p50Ns - p50), p50 / 32 + 1) << "n " << n << ": " << p.p50Ns << " vs " << p50;
		EXPECT_LE(std::abs(p.p99Ns - p99), p99 / 32 + 1) << "n " << n << ": " << p.p99Ns << " vs " << p99;
		EXPECT_GE(p.p99Ns, p.p50Ns);
	}
}

TEST(StageHistogram, APeriodSeesOnlyWhatCameSinceThePreviousSnapshot)
{
	StageHistogram h;
	StageHistogram::Snapshot s0, s1, s2, s3;
	h.snapshot(s0);
	for (int i = 0; i < 300; ++i)
		h.add(20'000'000); // a slow period: 20 ms
	h.snapshot(s1);
	for (int i = 0; i < 30; ++i)
		h.add(1'000'000 + i * 10'000); // then 1.00 .. 1.29 ms
	h.snapshot(s2);
	const StageHistogram::Period slow = StageHistogram::period(s0, s1);
	const StageHistogram::Period fast = StageHistogram::period(s1, s2);
	EXPECT_EQ(slow.count, 300u);
	EXPECT_NEAR(double(slow.p50Ns), 20e6, 20e6 / 32);
	EXPECT_EQ(fast.count, 30u);
	EXPECT_NEAR(double(fast.p50Ns), 1.15e6, 1.15e6 / 32) << "not mixed with the slow period";
	EXPECT_NEAR(double(fast.p99Ns), 1.29e6, 1.29e6 / 32);
	// Nothing added: an empty period reads 0, not the last period's figures.
	h.snapshot(s3);
	const StageHistogram::Period none = StageHistogram::period(s2, s3);
	EXPECT_EQ(none.count, 0u);
	EXPECT_EQ(none.p50Ns, 0);
	EXPECT_EQ(none.p99Ns, 0);
	// clear() (FrameLoop::init): a fresh start.
	h.clear();
	h.snapshot(s3);
	for (uint32_t c : s3)
		ASSERT_EQ(c, 0u);
}

TEST(StageHistogram, CountsThatWrapStillGiveThePeriod)
{
	// 2^32 samples would take 4.5 years at 30 Hz; the difference of two
	// snapshots is modulo 2^32, so a wrapped bucket still counts right.
	StageHistogram::Snapshot s0{}, s1{};
	const int b = StageHistogram::bucketOf(5'000'000);
	s0[size_t(b)] = 0xFFFFFFF0u;
	s1[size_t(b)] = 0x00000010u; // 32 samples later
	const StageHistogram::Period p = StageHistogram::period(s0, s1);
	EXPECT_EQ(p.count, 32u);
	EXPECT_NEAR(double(p.p50Ns), 5e6, 5e6 / 32);
}

} // namespace
