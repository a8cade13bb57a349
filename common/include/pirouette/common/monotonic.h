// SPDX-License-Identifier: Apache-2.0
#pragma once

// The one monotonic time source of the project: CLOCK_MONOTONIC in
// nanoseconds, and an absolute sleep on it. hal::MonotonicClock wraps these as
// a hal::Clock; the log's rate limiter uses them directly (common sits below hal).

#include <cerrno>
#include <cstdint>
#include <ctime>

namespace pirouette::common {

inline int64_t monotonicNs()
{
	timespec ts{};
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Absolute sleep (no drift from the time the call itself takes), restarted
// after signals.
inline void sleepUntilMonotonicNs(int64_t t)
{
	if (t < 0)
		t = 0;
	timespec ts{ time_t(t / 1'000'000'000), long(t % 1'000'000'000) };
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
	}
}

} // namespace pirouette::common
