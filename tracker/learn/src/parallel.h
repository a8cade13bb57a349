// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include <Eigen/Core>

namespace pirouette::learn {

// Runs body(begin, end) over [0, n) split into contiguous chunks, one per
// thread; every index is handled by exactly one thread, so results do not
// depend on the thread count.
template<typename Body>
void parallelRanges(Eigen::Index n, int threads, const Body &body)
{
	const int t = static_cast<int>(std::clamp<Eigen::Index>(threads, 1, std::max<Eigen::Index>(1, n)));
	if (t == 1) {
		body(Eigen::Index{ 0 }, n);
		return;
	}
	std::vector<std::thread> pool;
	for (int i = 1; i < t; ++i)
		pool.emplace_back([&, i] { body(n * i / t, n * (i + 1) / t); });
	body(Eigen::Index{ 0 }, n / t);
	for (std::thread &th : pool)
		th.join();
}

// Runs body(i) for i in [0, n), handing indices out one at a time (for items
// of very different cost).
template<typename Body>
void parallelItems(int n, int threads, const Body &body)
{
	const int t = std::clamp(threads, 1, std::max(1, n));
	std::atomic<int> next{ 0 };
	auto worker = [&] {
		for (int i = next++; i < n; i = next++)
			body(i);
	};
	std::vector<std::thread> pool;
	for (int i = 1; i < t; ++i)
		pool.emplace_back(worker);
	worker();
	for (std::thread &th : pool)
		th.join();
}

} // namespace pirouette::learn
