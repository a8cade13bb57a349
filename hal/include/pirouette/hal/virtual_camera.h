// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the cameras of the virtual backends (hal/replay, hal/sim) share: the
// name and rig index, the lifecycle state, the checks of configure() and the
// buffers it allocates (lent out until release()). Each backend adds its own
// source of frames.

#include <string>

#include "pirouette/hal/buffer_pool.h"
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
	// Streaming or Recovering -> Configured, every buffer back (after
	// onStop()); -EBUSY in any other state.
	Status stop() final
	{
		if (state_ != CameraState::Streaming && state_ != CameraState::Recovering)
			return Status::error(-EBUSY, "virtual camera: not streaming");
		onStop();
		buffers_.freeAll();
		state_ = CameraState::Configured;
		return Status::ok();
	}
	// A dequeued buffer back: Lent -> Free (-EINVAL for one not lent out).
	Status release(const FrameBuffer &frame) final { return buffers_.release(frame); }

protected:
	explicit VirtualCamera(CameraState initial) : state_(initial) {}
	virtual CameraState onStart() = 0;
	// Before stop() takes every buffer back (default: nothing more).
	virtual void onStop() {}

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
	// config_.bufferCount buffers of one image in config_'s size and format
	// (configure time: allocates).
	void allocateBuffers()
	{
		buffers_.allocate(config_.bufferCount, static_cast<size_t>(config_.height) * strideBytes());
	}
	// The FrameBuffer of buffer i as far as the configuration and the pool
	// fix it (pixels, size, format, camera, buffer index); the backend adds
	// the sequence numbers, times and flags.
	FrameBuffer describe(int i)
	{
		FrameBuffer f;
		f.data = buffers_.data(i);
		f.bytes = buffers_.bytes();
		f.width = config_.width;
		f.height = config_.height;
		f.stride = strideBytes();
		f.format = config_.format;
		f.camera = static_cast<uint32_t>(index_);
		f.bufferIndex = static_cast<uint32_t>(i);
		return f;
	}
	uint32_t strideBytes() const { return config_.width * (config_.format == PixelFormat::Grey ? 1u : 3u); }

	std::string name_;
	int index_ = 0; // in the rig
	CameraState state_;
	CameraConfig config_;
	BufferPool buffers_;
};

} // namespace pirouette::hal
