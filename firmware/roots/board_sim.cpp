// SPDX-License-Identifier: Apache-2.0
// Sim board composition root (host only: PNG decoding, mocap readers). Two
// sources, both on a virtual clock (hal::VirtualClock) so rig time runs as fast
// as the tracker does and every run is the same:
//  - a recording (--recording DIR, from `pirouette sim render`) replayed
//    through the replay Trigger/Cameras at its recorded timing;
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
#include "sim_motion.h"

namespace pirouette::firmware {

namespace {

class SimBoard final : public BoardRoot
{
public:
	const char *name() const override { return "sim"; }
	Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
		     std::string *error) override
	{
		if (rig.cameraCount() > kMaxCameras) {
			*error = "sim board: the rig has more cameras than the frame loop supports";
			return Status::error(-EINVAL, "too many cameras");
		}
		if (!opts.recordingDir.empty())
			return buildReplay(cfg, rig, opts, io, error);
		if (!cfg.sim.clip.empty())
			return buildLive(cfg, rig, io, error);
		*error = "sim board: no source: set sim.clip in the firmware config (a .bvh, an .asf with sim.amc, or "
			 "synthetic) to render the rig live, or pass --recording DIR (made by `pirouette sim render`)";
		return Status::error(-EINVAL, "no source");
	}

private:
	Status buildReplay(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			   std::string *error)
	{
		if (Status s = rec_.open(opts.recordingDir, error); !s)
			return s;
		const common::Rig &rr = rec_.rig();
		if (rr.cameraCount() != rig.cameraCount()) {
			*error = opts.recordingDir + "/rig.yaml has " + std::to_string(rr.cameraCount()) +
				 " cameras, the --rig has " + std::to_string(rig.cameraCount()) +
				 " (expected the same rig)";
			return Status::error(-EINVAL, "rig mismatch");
		}
		for (int c = 0; c < rig.cameraCount(); ++c)
			if (rr.cameras[size_t(c)].name != rig.cameras[size_t(c)].name) {
				*error = opts.recordingDir + "/rig.yaml: camera " + std::to_string(c) + " is '" +
					 rr.cameras[size_t(c)].name + "', the --rig says '" +
					 rig.cameras[size_t(c)].name + "'";
				return Status::error(-EINVAL, "rig mismatch");
			}
		// Start the virtual clock at 1 s, like the sim world (0 is "no time").
		session_ = std::make_unique<replay::ReplaySession>(rec_, clock_, replay::Timing::Recorded);
		hal::TriggerConfig tc;
		tc.rateNum = cfg.trigger.rateNum;
		tc.rateDen = cfg.trigger.rateDen;
		tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
		(void)session_->trigger().configure(tc);
		for (int c = 0; c < rig.cameraCount(); ++c) {
			if (Status s = startCamera(session_->camera(c), rig, c, cfg, error); !s)
				return s;
			io.cameras[size_t(c)] = &session_->camera(c);
			io.cameraNames[size_t(c)] = rig.cameras[size_t(c)].name + "=replay";
		}
		if (Status s = session_->trigger().start(); !s) {
			*error = std::string("replay trigger: ") + s.message();
			return s;
		}
		io.cameraCount = rig.cameraCount();
		io.trigger = &session_->trigger();
		io.clock = &clock_;
		io.perfClock = &perf_;
		return Status::ok();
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
		hal::TriggerConfig tc;
		tc.rateNum = cfg.trigger.rateNum;
		tc.rateDen = cfg.trigger.rateDen;
		tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
		if (Status s = world_->trigger().configure(tc); !s) {
			*error = std::string("sim trigger: ") + s.message();
			return s;
		}
		for (int c = 0; c < rig.cameraCount(); ++c) {
			if (Status s = startCamera(world_->camera(c), rig, c, cfg, error); !s)
				return s;
			io.cameras[size_t(c)] = &world_->camera(c);
			io.cameraNames[size_t(c)] = rig.cameras[size_t(c)].name + "=sim";
		}
		if (Status s = world_->trigger().start(); !s) {
			*error = std::string("sim trigger: ") + s.message();
			return s;
		}
		// Slot 0 fires at 1 s of rig time: start just before it, not with a
		// second of edge timeouts.
		world_->clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
		io.cameraCount = rig.cameraCount();
		io.trigger = &world_->trigger();
		io.clock = &world_->clock();
		io.perfClock = &perf_;
		// The clip's end ends the run (the subject would only hold its last pose).
		io.streamFrames = motion_.background + motion_.frames;
		return Status::ok();
	}

	static Status startCamera(hal::Camera &cam, const common::Rig &rig, int c, const FirmwareConfig &cfg,
				  std::string *error)
	{
		hal::CameraConfig cc;
		cc.width = uint32_t(rig.cameras[size_t(c)].imageWidth);
		cc.height = uint32_t(rig.cameras[size_t(c)].imageHeight);
		cc.format = hal::PixelFormat::Rgb24;
		cc.fpsNum = cfg.trigger.rateNum;
		cc.fpsDen = cfg.trigger.rateDen;
		Status s = cam.configure(cc);
		if (s)
			s = cam.start();
		if (!s)
			*error =
				std::string(cam.name()) + " camera " + rig.cameras[size_t(c)].name + ": " + s.message();
		return s;
	}

	replay::Recording rec_;
	hal::VirtualClock clock_{ 1'000'000'000 };
	replay::MonotonicClock perf_;
	std::unique_ptr<replay::ReplaySession> session_;
	SimMotion motion_;
	std::unique_ptr<sim::SimWorld> world_;
};

} // namespace

std::unique_ptr<BoardRoot> makeSimBoard() { return std::make_unique<SimBoard>(); }

} // namespace pirouette::firmware
