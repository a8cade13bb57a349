// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/hal/clock.h"

namespace pirouette::hal::test {

// A clock the test moves by hand; sleepUntilNs() jumps forward. Shared by the
// hardware-backend tests (v4l2, frameset, gpiod).
class ManualClock : public Clock
{
public:
	explicit ManualClock(int64_t start = 1'000'000'000) : now_(start) {}
	int64_t nowNs() const override { return now_; }
	void sleepUntilNs(int64_t t) override
	{
		++sleeps;
		if (t > now_)
			now_ = t;
	}
	void advance(int64_t dt) { now_ += dt; }
	int sleeps = 0;

private:
	int64_t now_;
};

} // namespace pirouette::hal::test
