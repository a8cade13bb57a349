// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the cameras of the virtual backends (hal/replay, hal/sim) share: the
// name, the lifecycle state and the checks of configure(). Each backend adds
// its own source of frames.

#include <string>

#include "pirouette/hal/camera.h"

namespace pirouette::hal {

class VirtualCamera : public Camera
{
public:
	const char *name() const override { return name_.c_str(); }
	CameraState state() const override { return state_; }
	// Configured -> what onStart() returns (Streaming, or Recovering for a
	// camera that is gone); -EBUSY in any other state.
	Status start() final
	{
		if (state_ != CameraState::Configured)
			return Status::error(-EBUSY, "virtual camera: start needs Configured");
		state_ = onStart();
		return Status::ok();
	}
	// Streaming or Recovering -> Configured, every buffer back (onStop());
	// -EBUSY in any other state.
	Status stop() final
	{
		if (state_ != CameraState::Streaming && state_ != CameraState::Recovering)
			return Status::error(-EBUSY, "virtual camera: not streaming");
		onStop();
		state_ = CameraState::Configured;
		return Status::ok();
	}

protected:
	explicit VirtualCamera(CameraState initial) : state_(initial) {}
	virtual CameraState onStart() = 0;
	virtual void onStop() = 0;

	// configure() is allowed in Opened or Configured (-EBUSY), for an image
	// of exactly width x height, in Rgb24, Bgr24 or Grey, with 1..32
	// buffers (-EINVAL).
	Status checkConfigure(const CameraConfig &c, int width, int height) const
	{
		if (state_ != CameraState::Opened && state_ != CameraState::Configured)
			return Status::error(-EBUSY, "virtual camera: configure needs Opened or Configured");
		if (static_cast<int>(c.width) != width || static_cast<int>(c.height) != height)
			return Status::error(-EINVAL,
					     "virtual camera: size must equal the rig calibration's image size");
		if (c.format != PixelFormat::Rgb24 && c.format != PixelFormat::Bgr24 && c.format != PixelFormat::Grey)
			return Status::error(-EINVAL, "virtual camera: formats are Rgb24, Bgr24, Grey");
		if (c.bufferCount < 1 || c.bufferCount > 32)
			return Status::error(-EINVAL, "virtual camera: bufferCount must be 1..32");
		return Status::ok();
	}

	std::string name_;
	CameraState state_;
	CameraConfig config_;
};

} // namespace pirouette::hal
