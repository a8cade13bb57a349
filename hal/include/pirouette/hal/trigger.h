// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::hal {

struct TriggerConfig {
	enum class Mode : uint8_t {
		Output,   // we drive a pulse train on an output line
		External, // an external master drives the line; we timestamp its edges
	};
	Mode mode = Mode::Output;
	uint32_t rateNum = 30; // pulses per second as a fraction
	uint32_t rateDen = 1;
	uint32_t pulseWidthUs = 1000;
	bool activeHigh = true;
};

// One trigger edge = one frame set. seq counts edges from start(), with no
// gaps for edges seen; a missed edge shows as a jump in seq.
struct TriggerEdge {
	uint64_t seq = 0;
	int64_t timestampNs = 0; // Clock time base (kernel timestamp on hardware)
};

class Trigger
{
public:
	virtual ~Trigger() = default;
	virtual Status configure(const TriggerConfig &config) = 0;
	virtual Status start() = 0;
	virtual Status stop() = 0;
	// Waits for the next edge (driving it when in Output mode). -EAGAIN on timeout.
	virtual Status waitEdge(TriggerEdge &out, int64_t timeoutNs) = 0;
	// Trigger slots that produced no edge: output mode, slots not fired
	// (late); external mode, edges missed (gaps). For the run report; read
	// it when no waitEdge() is under way.
	virtual uint64_t skippedSlots() const { return 0; }
};

} // namespace pirouette::hal
