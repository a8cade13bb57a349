// SPDX-License-Identifier: Apache-2.0
#pragma once

// A fixed histogram of stage times for the 1 Hz health record's per-stage
// p50 / p99 (hal::StatusRecord::stages): the frame loop's threads add()
// every sample (a relaxed atomic increment: no allocation, no lock, the
// memory is part of the object), the supervisor takes a snapshot once per
// status period and reads the percentiles of what was added since the
// previous snapshot (counts only grow; the difference of two snapshots is
// the period's histogram, modulo 2^32, so no reset races with the loop).
//
// Buckets are log-linear (HdrHistogram-like): 16 per power of two, so a
// bucket is at most 1/16 of its lower edge wide and the reported midpoint is
// within 3.2 % of any sample in it; 0..15 ns are exact; everything from
// 2^36 ns (68.7 s) up shares the last bucket.

#include <array>
#include <atomic>
#include <cstdint>

namespace pirouette::firmware {

class StageHistogram
{
public:
	static constexpr int kSubBits = 4;
	static constexpr int kSub = 1 << kSubBits;
	static constexpr int kMaxExponent = 35; // the last full octave: [2^35, 2^36) ns
	static constexpr int kBuckets = (kMaxExponent - kSubBits + 2) * kSub;

	using Snapshot = std::array<uint32_t, kBuckets>;

	static int bucketOf(int64_t ns)
	{
		if (ns < kSub)
			return ns < 0 ? 0 : int(ns);
		const uint64_t v = uint64_t(ns);
		const int e = 63 - __builtin_clzll(v);
		if (e > kMaxExponent)
			return kBuckets - 1;
		return (e - kSubBits + 1) * kSub + int((v >> (e - kSubBits)) & (kSub - 1));
	}
	// The midpoint of bucket b (ns).
	static int64_t valueOf(int b)
	{
		if (b < kSub)
			return b;
		const int e = b / kSub + kSubBits - 1;
		const int64_t width = int64_t(1) << (e - kSubBits);
		const int64_t lower = int64_t(kSub + b % kSub) << (e - kSubBits);
		return lower + width / 2;
	}

	void add(int64_t ns) { counts_[size_t(bucketOf(ns))].fetch_add(1, std::memory_order_relaxed); }
	void snapshot(Snapshot &out) const
	{
		for (size_t i = 0; i < out.size(); ++i)
			out[i] = counts_[i].load(std::memory_order_relaxed);
	}
	void clear()
	{
		for (std::atomic<uint32_t> &c : counts_)
			c.store(0, std::memory_order_relaxed);
	}

	// The samples added between `before` and `after` (two snapshots of one
	// histogram): their count, and their p50 / p99 in ns by nearest rank as
	// the run report computes them (the sample at index n/2 and
	// min(n-1, floor(0.99 n)) of the sorted period), as bucket midpoints.
	struct Period {
		uint64_t count = 0;
		int64_t p50Ns = 0, p99Ns = 0;
	};
	static Period period(const Snapshot &before, const Snapshot &after)
	{
		Period p;
		for (int b = 0; b < kBuckets; ++b)
			p.count += uint32_t(after[size_t(b)] - before[size_t(b)]);
		if (p.count == 0)
			return p;
		const uint64_t r50 = p.count / 2;
		const uint64_t r99 = p.count - 1 < p.count * 99 / 100 ? p.count - 1 : p.count * 99 / 100;
		uint64_t seen = 0;
		bool have50 = false;
		for (int b = 0; b < kBuckets; ++b) {
			seen += uint32_t(after[size_t(b)] - before[size_t(b)]);
			if (!have50 && seen > r50) {
				p.p50Ns = valueOf(b);
				have50 = true;
			}
			if (seen > r99) {
				p.p99Ns = valueOf(b);
				break;
			}
		}
		return p;
	}

private:
	std::array<std::atomic<uint32_t>, kBuckets> counts_{};
};

} // namespace pirouette::firmware
