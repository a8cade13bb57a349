// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <atomic>
#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/gpiod/gpio_line.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"

namespace pirouette::gpiod {

struct GpioTriggerOptions {
	char chip[32] = "gpiochip0"; // name, /dev path, label or number
	unsigned line = 0;           // line offset on the chip
	// Output mode: a slot is skipped (not fired late) when the frame loop
	// comes back more than this after it; the sequence still counts fired
	// pulses only, and the skip is counted.
	int64_t maxLateNs = 2'000'000;
	int64_t reopenIntervalNs = 1'000'000'000;
};

struct GpioTriggerStats {
	uint64_t pulses = 0;       // output mode: pulses driven
	uint64_t skippedSlots = 0; // output mode: slots missed because the loop was late
	uint64_t edges = 0;        // external mode: edges seen
	uint64_t missedEdges = 0;  // external mode: inferred from time gaps
	uint64_t timeouts = 0;
	uint64_t lineErrors = 0;
	uint64_t lostWaits = 0; // waitEdge() calls that slept out a lost line (Recovering)
};

// Trigger on a GPIO line. Output: drives one pulse per waitEdge() at the
// configured rate (the schedule is t0 + k * period computed exactly, so it
// does not drift), sleeping on the Clock until the slot and for the pulse
// width. External: waits for an edge from a sync master and reports its
// kernel timestamp; missed edges (inferred from a gap of more than 1.5
// nominal periods) show as a jump in seq.
// States: Closed -configure()-> Configured -start()-> Streaming; a line error
// -> Recovering (re-requests the line itself every reopenIntervalNs; until
// then waitEdge() sleeps out its timeout and returns -ENODEV, it never
// returns at once, so a lost line cannot make the frame loop spin).
class GpioTrigger final : public hal::Trigger
{
public:
	enum class State : uint8_t { Closed, Configured, Streaming, Recovering };

	GpioTrigger(GpioLine &line, hal::Clock &clock, const GpioTriggerOptions &options);
	~GpioTrigger() override;
	Status configure(const hal::TriggerConfig &config) override;
	Status start() override;
	// After a configure() that failed only because the line could not be
	// requested (the chip is missing): starts in Recovering, so waitEdge()
	// requests the line every reopenIntervalNs (sleeping in between) and the
	// box runs, in state "no trigger", until the chip appears.
	Status startWithoutLine();
	Status stop() override;
	Status waitEdge(hal::TriggerEdge &out, int64_t timeoutNs) override;
	uint64_t skippedSlots() const override { return stats_.skippedSlots + stats_.missedEdges; }

	State state() const { return state_.load(std::memory_order_relaxed); } // any thread
	const GpioTriggerStats &stats() const { return stats_; }
	int64_t periodNs() const { return periodNs_; }

private:
	int64_t slotNs(uint64_t k) const;
	Status request();
	Status waitOutput(hal::TriggerEdge &out, int64_t timeoutNs);
	Status waitExternal(hal::TriggerEdge &out, int64_t timeoutNs);
	Status lineFailed(int err, const char *what);

	GpioLine &line_;
	hal::Clock &clock_;
	GpioTriggerOptions options_;
	hal::TriggerConfig config_{};
	std::atomic<State> state_{ State::Closed };
	bool requestFailed_ = false; // the last configure() was valid but its request failed
	int64_t periodNs_ = 0;
	int64_t t0_ = 0;
	uint64_t slot_ = 0; // next output slot
	uint64_t seq_ = 0;
	bool haveEdge_ = false;
	int64_t lastEdgeNs_ = 0;
	int64_t nextReopenNs_ = 0;
	GpioTriggerStats stats_{};
};

} // namespace pirouette::gpiod
