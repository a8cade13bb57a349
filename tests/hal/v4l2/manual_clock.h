// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/hal/virtual_clock.h"

namespace pirouette::hal::test {

// The tests' fake clock: the virtual clock of the simulator (hal::VirtualClock,
// sleepUntilNs() jumps forward), starting at 1 s. Shared by the
// hardware-backend tests (v4l2, frameset, gpiod).
class ManualClock : public VirtualClock
{
public:
	explicit ManualClock(int64_t start = 1'000'000'000) : VirtualClock(start) {}
	void advance(int64_t dt) { advanceNs(dt); }
};

} // namespace pirouette::hal::test
