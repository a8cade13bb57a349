// SPDX-License-Identifier: Apache-2.0
#pragma once

// Paced output for the boards that run on a virtual clock (sim, replay): the
// loop computes as fast as it can, and the Pacer holds each pose until the
// real (monotonic) time that corresponds to its stream time, so a receiver
// sees the rig's frame rate (30 Hz from the sim trigger, the recorded timing
// from a replay) instead of bursts at compute speed.
//
// Stream time -> real time: real = anchorReal + (stream - anchorStream), the
// anchor taken at the first frame. Sleeps are to absolute targets, so a late
// wake-up delays one pose but never shifts the schedule; a frame that is more
// than maxLagNs behind (a stall) restarts the schedule at itself instead of
// bursting to catch up, and stream time going backwards (a new recording)
// restarts it too. Allocation-free; the Clock does the sleeping.

#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/hal/clock.h"

namespace pirouette::firmware {

struct PacerStats {
	uint64_t frames = 0;
	uint64_t waited = 0;    // frames that slept until their time
	uint64_t late = 0;      // frames already past their time (published at once)
	uint64_t reanchors = 0; // schedule restarts (stall > maxLag, time going back)
	int64_t maxLateNs = 0;  // worst lateness of a frame that did not restart
	// Real time at which pace() returned for the first and the last frame:
	// the mean output period over the run (restarts included).
	int64_t firstOutNs = 0, lastOutNs = 0;
	double meanPeriodNs() const { return frames > 1 ? double(lastOutNs - firstOutNs) / double(frames - 1) : 0.0; }
};

class Pacer
{
public:
	// realClock: the box's monotonic clock (not the virtual rig clock).
	// maxLagNs > 0: how far behind schedule a frame may fall before the
	// schedule restarts at it (e.g. two frame periods).
	Status init(hal::Clock &realClock, int64_t maxLagNs);
	// Blocks until the real time of stream time `streamNs` (the pose's
	// exposure time on the rig clock). Call right before publishing.
	void pace(int64_t streamNs);
	// Restart the schedule at the next pace().
	void reset() { anchored_ = false; }
	const PacerStats &stats() const { return stats_; }

private:
	void paceOnce(int64_t streamNs);
	hal::Clock *clock_ = nullptr;
	int64_t maxLagNs_ = 0;
	bool anchored_ = false;
	int64_t anchorReal_ = 0, anchorStream_ = 0, lastStream_ = 0;
	PacerStats stats_{};
};

} // namespace pirouette::firmware
