// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/monotonic.h"

namespace pirouette::hal {

// Time is a service: logic asks a Clock, never the OS. Monotonic nanoseconds.
// The simulator owns virtual time, so a test can run a minute of rig time in a
// second, deterministically.
class Clock
{
public:
	virtual ~Clock() = default;
	virtual int64_t nowNs() const = 0;
	// Blocks (or, in simulation, advances virtual time) until nowNs() >= t.
	virtual void sleepUntilNs(int64_t t) = 0;
};

// CLOCK_MONOTONIC (the box, replay at recorded speed, stage timings), with
// absolute clock_nanosleep: the one real clock every board and tool uses.
class MonotonicClock final : public Clock
{
public:
	int64_t nowNs() const override { return common::monotonicNs(); }
	void sleepUntilNs(int64_t t) override { common::sleepUntilMonotonicNs(t); }
};

} // namespace pirouette::hal
