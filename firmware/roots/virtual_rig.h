// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the boards on a virtual rig (board_replay.cpp: a recording;
// board_sim.cpp: the simulated rig) share: the check that the rig fits the
// frame loop and, once their backends exist, the trigger configured from
// cfg.trigger, every camera configured (the rig calibration's size, RGB24,
// the trigger's rate) and started, the trigger started, and all of it
// handed over as the BoardIo on the rig's clock.

#include <array>
#include <string>

#include "pirouette/common/rig.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"

#include "roots/board.h"

namespace pirouette::firmware {

struct VirtualRig {
	const char *source = ""; // "replay", "sim": in errors, and the report's "<camera>=<source>"
	hal::Trigger *trigger = nullptr;
	std::array<hal::Camera *, kMaxCameras> cameras{}; // rig order, rig.cameraCount() of them
	hal::Clock *clock = nullptr;                      // rig time (virtual)
	hal::Clock *perfClock = nullptr;                  // CLOCK_MONOTONIC: stage timings
};

// The board of a virtual rig: build() refuses a rig with more cameras than
// the frame loop takes, then the board builds its backends (buildRig()) and
// hands them to startRig().
class VirtualRigBoard : public BoardRoot
{
public:
	Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
		     std::string *error) final;

protected:
	virtual Status buildRig(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
				std::string *error) = 0;
	// Configures and starts v's trigger and cameras for rig and fills io's
	// trigger, cameras, names and clocks. error names the device that failed.
	static Status startRig(const FirmwareConfig &cfg, const common::Rig &rig, const VirtualRig &v, BoardIo &io,
			       std::string *error);
};

} // namespace pirouette::firmware
