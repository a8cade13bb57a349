// SPDX-License-Identifier: Apache-2.0
#pragma once

// Most USB and CSI cameras offer YUYV (and MJPEG) but no RGB, while the
// evidence stage takes 3-channel colour. YuyvToRgbCamera sits in front of a
// camera configured for YUYV and lends RGB24 frames: each frame is converted
// (v4l2::yuyvToRgb, BT.601) into one of bufferCount RGB buffers allocated in
// configure(), and the YUYV buffer goes back to the driver at once. Nothing
// allocates once streaming.

#include <cstdint>

#include "pirouette/hal/buffer_pool.h"
#include "pirouette/hal/camera.h"

namespace pirouette::firmware {

class YuyvToRgbCamera final : public hal::Camera
{
public:
	explicit YuyvToRgbCamera(hal::Camera &inner) : inner_(inner) {}

	const char *name() const override { return inner_.name(); }
	hal::CameraState state() const override { return inner_.state(); }
	// config.format must be Rgb24 (what this camera lends); the inner camera
	// is configured for YUYV at the same size and rate.
	Status configure(const hal::CameraConfig &config) override;
	Status start() override;
	Status stop() override;
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;
	Status release(const hal::FrameBuffer &frame) override;

	uint64_t convertedFrames() const { return converted_; }

private:
	hal::Camera &inner_;
	hal::BufferPool rgb_;
	uint32_t width_ = 0, height_ = 0;
	uint64_t converted_ = 0;
};

} // namespace pirouette::firmware
