// SPDX-License-Identifier: Apache-2.0
#pragma once

// Composition root of the simulated box: the sim world's trigger, clock and
// cameras, configured and started, handed out as HAL interfaces. The frame
// loop, evidence and tracker are built on top by the caller (cli/run.cpp)
// exactly as on the hardware root; only this file knows it is a simulator.

#include <array>
#include <string>

#include "loop.h"
#include "pirouette/common/rig.h"
#include "pirouette/sim/world.h"

namespace pirouette::firmware {

// The synthetic walker of the simulator as the subject (no mocap file needed).
class WalkerScene : public sim::SceneSource
{
public:
	double rateHz = 30.0;
	void sceneAt(uint64_t slot, int64_t slotNs, bool background, sim::Scene &scene) override;
};

struct SimRoot {
	common::Rig rig;
	sim::SimWorld world;
	WalkerScene walker;
	std::array<hal::Camera *, kMaxCameras> cameras{};
	int cameraCount = 0;

	// rigPath: config/rigs/*.yaml; simConfigPath: optional faults/noise file.
	Status build(const std::string &rigPath, const std::string &simConfigPath, uint64_t seed, std::string *error);
};

} // namespace pirouette::firmware
