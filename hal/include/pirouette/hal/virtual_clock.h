// SPDX-License-Identifier: Apache-2.0
#pragma once

// Virtual time, shared by the backends that own it (hal/sim, and hal/replay on
// a virtual clock) and by the tests' fake clock: a Clock that moves only when
// someone sleeps on it or moves it, plus the one timed wait those backends'
// Trigger::waitEdge and Camera::dequeue are built from.

#include <cstdint>
#include <limits>

#include "pirouette/hal/clock.h"

namespace pirouette::hal {

// Where a virtual rig's time starts (0 reads as "no time"): the sim world's
// first trigger slot, the replay board's first recorded edge.
inline constexpr int64_t kVirtualRigStartNs = 1'000'000'000;

class VirtualClock : public Clock
{
public:
	// Told after every move of time (also a sleep into the past), so that a
	// simulator can process what has come due (SimWorld::pump).
	class Listener
	{
	public:
		virtual void timeMoved() = 0;

	protected:
		~Listener() = default;
	};

	explicit VirtualClock(int64_t startNs = 0) : now_(startNs) {}
	int64_t nowNs() const override { return now_; }
	// Jumps to t (never backwards); counts the sleep.
	void sleepUntilNs(int64_t t) override
	{
		++sleeps_;
		moveTo(t);
	}
	// Moves time forward by dt (the work of the caller), not a sleep.
	void advanceNs(int64_t dt) { moveTo(now_ + dt); }
	int sleeps() const { return sleeps_; }
	void setListener(Listener *l) { listener_ = l; }

private:
	void moveTo(int64_t t)
	{
		if (t > now_)
			now_ = t;
		if (listener_)
			listener_->timeMoved();
	}

	int64_t now_;
	int sleeps_ = 0;
	Listener *listener_ = nullptr;
};

// now + timeoutNs, a negative timeout taken as 0 and saturating at the
// largest time (a timeout of INT64_MAX means "no deadline", not overflow).
inline int64_t deadlineAfter(const Clock &clock, int64_t timeoutNs)
{
	const int64_t now = clock.nowNs();
	const int64_t t = timeoutNs > 0 ? timeoutNs : 0;
	return now > std::numeric_limits<int64_t>::max() - t ? std::numeric_limits<int64_t>::max() : now + t;
}

// One step of a wait with a deadline: sleeps until eventNs when it is not
// later than deadlineNs (true), else until the deadline (false: timed out,
// unless sleeping to the deadline made something else ready).
inline bool sleepTowards(Clock &clock, int64_t eventNs, int64_t deadlineNs)
{
	if (eventNs > deadlineNs) {
		clock.sleepUntilNs(deadlineNs);
		return false;
	}
	clock.sleepUntilNs(eventNs);
	return true;
}

} // namespace pirouette::hal
