// SPDX-License-Identifier: Apache-2.0
#include "roots/virtual_rig.h"

namespace pirouette::firmware {

Status VirtualRigBoard::build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			      std::string *error)
{
	if (rig.cameraCount() > kMaxCameras) {
		*error = std::string(name()) + " board: the rig has " + std::to_string(rig.cameraCount()) +
			 " cameras, the frame loop takes at most " + std::to_string(kMaxCameras);
		return Status::error(-EINVAL, "too many cameras");
	}
	return buildRig(cfg, rig, opts, io, error);
}

Status VirtualRigBoard::startRig(const FirmwareConfig &cfg, const common::Rig &rig, const VirtualRig &v, BoardIo &io,
				 std::string *error)
{
	hal::TriggerConfig tc;
	tc.rateNum = cfg.trigger.rateNum;
	tc.rateDen = cfg.trigger.rateDen;
	tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
	if (Status s = v.trigger->configure(tc); !s) {
		*error = std::string(v.source) + " trigger: " + s.message();
		return s;
	}
	for (int c = 0; c < rig.cameraCount(); ++c) {
		const common::CameraCalibration &cal = rig.cameras[size_t(c)];
		hal::Camera &cam = *v.cameras[size_t(c)];
		hal::CameraConfig cc;
		cc.width = uint32_t(cal.imageWidth);
		cc.height = uint32_t(cal.imageHeight);
		cc.format = hal::PixelFormat::Rgb24;
		cc.fpsNum = cfg.trigger.rateNum;
		cc.fpsDen = cfg.trigger.rateDen;
		Status s = cam.configure(cc);
		if (s)
			s = cam.start();
		if (!s) {
			*error = std::string(v.source) + " camera " + cal.name + ": " + s.message();
			return s;
		}
		io.cameras[size_t(c)] = &cam;
		io.cameraNames[size_t(c)] = cal.name + "=" + v.source;
	}
	if (Status s = v.trigger->start(); !s) {
		*error = std::string(v.source) + " trigger: " + s.message();
		return s;
	}
	io.cameraCount = rig.cameraCount();
	io.trigger = v.trigger;
	io.clock = v.clock;
	io.perfClock = v.perfClock;
	return Status::ok();
}

} // namespace pirouette::firmware
