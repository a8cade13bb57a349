// SPDX-License-Identifier: Apache-2.0
// Replay board composition root: a recording (`pirouette sim render`, or
// captured on a box) replayed through the replay Trigger/Cameras (hal_replay,
// PNGs decoded by libspng) at its recorded timing on a virtual clock
// (hal::VirtualClock, as the sim world's: rig time runs as fast as the
// tracker does, every run is the same). In every build, the cross builds included: `pirouette
// firmware --board replay --recording DIR` runs a recording end to end on
// the box's architecture. The sim board's --recording mode is this board.
#include <cerrno>
#include <memory>

#include "pirouette/replay/replay.h"

#include "roots/board.h"
#include "roots/virtual_rig.h"

namespace pirouette::firmware {

namespace {

class ReplayBoard final : public VirtualRigBoard
{
public:
	const char *name() const override { return "replay"; }

private:
	Status buildRig(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			std::string *error) override
	{
		if (opts.recordingDir.empty()) {
			*error = "no recording: pass --recording DIR (made by `pirouette sim render`)";
			return Status::error(-EINVAL, "no recording");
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
		VirtualRig v;
		v.source = "replay";
		v.trigger = &session_->trigger();
		for (int c = 0; c < rig.cameraCount(); ++c)
			v.cameras[size_t(c)] = &session_->camera(c);
		v.clock = &clock_;
		v.perfClock = &perf_;
		return startRig(cfg, rig, v, io, error);
	}

	replay::Recording rec_;
	hal::VirtualClock clock_{ hal::kVirtualRigStartNs };
	hal::MonotonicClock perf_;
	std::unique_ptr<replay::ReplaySession> session_;
};

} // namespace

std::unique_ptr<BoardRoot> makeReplayBoard() { return std::make_unique<ReplayBoard>(); }

} // namespace pirouette::firmware
