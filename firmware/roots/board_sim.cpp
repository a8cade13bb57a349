// SPDX-License-Identifier: Apache-2.0
// Sim board composition root: a recording (from `pirouette sim render`)
// replayed through the replay Trigger/Cameras at its recorded timing on a
// virtual clock (sim::SimClock), so a minute of rig time runs as fast as the
// tracker does and every run is the same. Host-only (PNG decoding).
#include <memory>

#include "pirouette/replay/replay.h"
#include "pirouette/sim/world.h"
#include "roots/board.h"

namespace pirouette::firmware {

namespace {

class SimBoard final : public BoardRoot
{
public:
	const char *name() const override { return "sim"; }
	Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
		     std::string *error) override
	{
		if (opts.recordingDir.empty()) {
			*error = "sim board: --recording DIR is required (make one with `pirouette sim render`)";
			return Status::error(-EINVAL, "no recording");
		}
		if (Status s = rec_.open(opts.recordingDir, error); !s)
			return s;
		const common::Rig &rr = rec_.rig();
		if (rr.cameraCount() != rig.cameraCount()) {
			*error = opts.recordingDir + "/rig.yaml has " + std::to_string(rr.cameraCount()) +
				 " cameras, the --rig has " + std::to_string(rig.cameraCount()) + " (expected the same rig)";
			return Status::error(-EINVAL, "rig mismatch");
		}
		for (int c = 0; c < rig.cameraCount(); ++c)
			if (rr.cameras[size_t(c)].name != rig.cameras[size_t(c)].name) {
				*error = opts.recordingDir + "/rig.yaml: camera " + std::to_string(c) + " is '" +
					 rr.cameras[size_t(c)].name + "', the --rig says '" + rig.cameras[size_t(c)].name + "'";
				return Status::error(-EINVAL, "rig mismatch");
			}
		if (rig.cameraCount() > kMaxCameras) {
			*error = "sim board: the rig has more cameras than the frame loop supports";
			return Status::error(-EINVAL, "too many cameras");
		}
		// Start the virtual clock at 1 s, like the sim world (0 is "no time").
		session_ = std::make_unique<replay::ReplaySession>(rec_, clock_, replay::Timing::Recorded);
		hal::TriggerConfig tc;
		tc.rateNum = cfg.trigger.rateNum;
		tc.rateDen = cfg.trigger.rateDen;
		tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
		(void)session_->trigger().configure(tc);
		for (int c = 0; c < rig.cameraCount(); ++c) {
			hal::CameraConfig cc;
			cc.width = uint32_t(rig.cameras[size_t(c)].imageWidth);
			cc.height = uint32_t(rig.cameras[size_t(c)].imageHeight);
			cc.format = hal::PixelFormat::Rgb24;
			if (Status s = session_->camera(c).configure(cc); !s) {
				*error = "replay camera " + rig.cameras[size_t(c)].name + ": " + s.message();
				return s;
			}
			if (Status s = session_->camera(c).start(); !s) {
				*error = "replay camera " + rig.cameras[size_t(c)].name + ": " + s.message();
				return s;
			}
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

private:
	replay::Recording rec_;
	sim::SimClock clock_{ 1'000'000'000 };
	replay::MonotonicClock perf_;
	std::unique_ptr<replay::ReplaySession> session_;
};

} // namespace

std::unique_ptr<BoardRoot> makeSimBoard()
{
	return std::make_unique<SimBoard>();
}

} // namespace pirouette::firmware
