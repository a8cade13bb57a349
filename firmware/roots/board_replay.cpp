// SPDX-License-Identifier: Apache-2.0
// Replay board composition root: a recording (`pirouette sim render`, or
// captured on a box) replayed through the replay Trigger/Cameras (hal_replay,
// PNGs decoded by libspng) at its recorded timing on a virtual clock
// (sim::SimClock-like: rig time runs as fast as the tracker does, every run
// is the same). In every build, the cross builds included: `pirouette
// firmware --board replay --recording DIR` runs a recording end to end on
// the box's architecture. The sim board's --recording mode is this board.
#include <cerrno>
#include <memory>

#include "pirouette/replay/replay.h"

#include "roots/board.h"

namespace pirouette::firmware {

namespace {

// Virtual rig time: sleeping advances it at once (no waiting).
class VirtualClock final : public hal::Clock
{
public:
	explicit VirtualClock(int64_t startNs) : now_(startNs) {}
	int64_t nowNs() const override { return now_; }
	void sleepUntilNs(int64_t t) override
	{
		if (t > now_)
			now_ = t;
	}

private:
	int64_t now_;
};

class ReplayBoard final : public BoardRoot
{
public:
	const char *name() const override { return "replay"; }
	Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
		     std::string *error) override
	{
		if (opts.recordingDir.empty()) {
			*error = "no recording: pass --recording DIR (made by `pirouette sim render`)";
			return Status::error(-EINVAL, "no recording");
		}
		if (rig.cameraCount() > kMaxCameras) {
			*error = "the rig has more cameras than the frame loop supports";
			return Status::error(-EINVAL, "too many cameras");
		}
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
		session_ = std::make_unique<replay::ReplaySession>(rec_, clock_, replay::Timing::Recorded);
		hal::TriggerConfig tc;
		tc.rateNum = cfg.trigger.rateNum;
		tc.rateDen = cfg.trigger.rateDen;
		tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
		(void)session_->trigger().configure(tc);
		for (int c = 0; c < rig.cameraCount(); ++c) {
			hal::Camera &cam = session_->camera(c);
			hal::CameraConfig cc;
			cc.width = uint32_t(rig.cameras[size_t(c)].imageWidth);
			cc.height = uint32_t(rig.cameras[size_t(c)].imageHeight);
			cc.format = hal::PixelFormat::Rgb24;
			cc.fpsNum = cfg.trigger.rateNum;
			cc.fpsDen = cfg.trigger.rateDen;
			Status s = cam.configure(cc);
			if (s)
				s = cam.start();
			if (!s) {
				*error = std::string("replay camera ") + rig.cameras[size_t(c)].name + ": " +
					 s.message();
				return s;
			}
			io.cameras[size_t(c)] = &cam;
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
	VirtualClock clock_{ 1'000'000'000 }; // 1 s, like the sim world (0 is "no time")
	hal::MonotonicClock perf_;
	std::unique_ptr<replay::ReplaySession> session_;
};

} // namespace

std::unique_ptr<BoardRoot> makeReplayBoard() { return std::make_unique<ReplayBoard>(); }

} // namespace pirouette::firmware
