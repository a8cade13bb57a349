// SPDX-License-Identifier: Apache-2.0
// Sim board composition root (host only: PNG decoding, mocap readers). Two
// sources, both on a virtual clock (hal::VirtualClock) so rig time runs as fast
// as the tracker does and every run is the same:
//  - a recording (--recording DIR, from `pirouette sim render`): the replay
//    board (board_replay.cpp), recorded timing;
//  - live (no recording, `sim.clip` in the firmware config): the simulated
//    rig (SimTrigger + SimCameras + renderer, hal_sim) renders the subject of
//    a mocap clip (sim_motion.h) into every camera as the loop asks for frames.
#include <unistd.h>

#include <exception>
#include <memory>

#include "pirouette/replay/replay.h"
#include "pirouette/sim/config.h"
#include "pirouette/sim/world.h"

#include "roots/board.h"
#include "roots/virtual_rig.h"
#include "sim_motion.h"

namespace pirouette::firmware {

namespace {

class SimBoard final : public VirtualRigBoard
{
public:
	const char *name() const override { return "sim"; }

private:
	Status buildRig(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			std::string *error) override
	{
		if (!opts.recordingDir.empty())
			return buildReplay(cfg, rig, opts, io, error);
		if (!cfg.sim.clip.empty())
			return buildLive(cfg, rig, io, error);
		*error = "sim board: no source: set sim.clip in the firmware config (a .bvh, an .asf with sim.amc, or "
			 "synthetic) to render the rig live, or pass --recording DIR (made by `pirouette sim render`)";
		return Status::error(-EINVAL, "no source");
	}

	// A recording: the replay board (roots/board_replay.cpp), the same in
	// host and cross builds.
	Status buildReplay(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			   std::string *error)
	{
		replay_ = makeReplayBoard();
		return replay_->build(cfg, rig, opts, io, error);
	}

	Status buildLive(const FirmwareConfig &cfg, const common::Rig &rig, BoardIo &io, std::string *error)
	{
		const SimSettings &m = cfg.sim;
		sim::SimConfig sc;
		if (!m.faults.empty() && !sim::loadSimConfig(m.faults, rig.cameraCount(), sc, error)) {
			*error = "sim.faults: " + *error;
			return Status::error(-EINVAL, "bad sim config");
		}
		sc.cameras.resize(size_t(rig.cameraCount()));
		sc.backgroundFrames = m.backgroundFrames;
		std::vector<std::string> clip{ m.clip };
		if (m.clip != "synthetic" && ::access(m.clip.c_str(), R_OK) != 0) {
			*error = "sim.clip: cannot read '" + m.clip + "' (paths are relative to the working directory)";
			return Status::error(-ENOENT, "no clip");
		}
		if (!m.amc.empty()) {
			if (::access(m.amc.c_str(), R_OK) != 0) {
				*error = "sim.amc: cannot read '" + m.amc +
					 "' (paths are relative to the working directory)";
				return Status::error(-ENOENT, "no clip");
			}
			clip.push_back(m.amc);
		}
		MotionOptions mo;
		mo.rateHz = rig.frameRateHz;
		mo.background = uint64_t(m.backgroundFrames);
		mo.frames = m.frames;
		if (!sim::BodyShape::preset(m.shape.c_str(), mo.shape)) {
			*error = "sim.shape: unknown preset '" + m.shape + "'";
			return Status::error(-EINVAL, "bad shape");
		}
		try {
			loadMotion(clip, mo, motion_);
		} catch (const std::exception &e) {
			*error = std::string("sim.clip: ") + e.what();
			return Status::error(-EINVAL, "bad clip");
		}
		world_ = std::make_unique<sim::SimWorld>();
		if (Status s = world_->init(rig, sc, &motion_); !s) {
			*error = std::string("sim world: ") + s.message();
			return s;
		}
		VirtualRig v;
		v.source = "sim";
		v.trigger = &world_->trigger();
		for (int c = 0; c < rig.cameraCount(); ++c)
			v.cameras[size_t(c)] = &world_->camera(c);
		v.clock = &world_->clock();
		v.perfClock = &perf_;
		if (Status s = startRig(cfg, rig, v, io, error); !s)
			return s;
		// Slot 0 fires at 1 s of rig time: start just before it, not with a
		// second of edge timeouts.
		world_->clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
		// The clip's end ends the run (the subject would only hold its last pose).
		io.streamFrames = motion_.background + motion_.frames;
		return Status::ok();
	}

	std::unique_ptr<BoardRoot> replay_;
	replay::MonotonicClock perf_;
	SimMotion motion_;
	std::unique_ptr<sim::SimWorld> world_;
};

} // namespace

std::unique_ptr<BoardRoot> makeSimBoard() { return std::make_unique<SimBoard>(); }

} // namespace pirouette::firmware
