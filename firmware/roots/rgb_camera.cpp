// SPDX-License-Identifier: Apache-2.0
#include "roots/rgb_camera.h"

#include "pirouette/v4l2/camera.h"

namespace pirouette::firmware {

Status YuyvToRgbCamera::configure(const hal::CameraConfig &config)
{
	if (config.format != hal::PixelFormat::Rgb24)
		return Status::error(-EINVAL, "yuyv->rgb camera: lends RGB24 only");
	hal::CameraConfig inner = config;
	inner.format = hal::PixelFormat::Yuyv;
	if (Status s = inner_.configure(inner); !s)
		return s;
	width_ = config.width;
	height_ = config.height;
	rgb_.allocate(config.bufferCount, size_t(width_) * height_ * 3);
	return Status::ok();
}

Status YuyvToRgbCamera::start()
{
	rgb_.freeAll();
	return inner_.start();
}

Status YuyvToRgbCamera::stop()
{
	rgb_.freeAll();
	return inner_.stop();
}

Status YuyvToRgbCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	hal::FrameBuffer f;
	if (Status s = inner_.dequeue(f, timeoutNs); !s)
		return s;
	const int i = rgb_.firstFree();
	const bool sizeOk = f.format == hal::PixelFormat::Yuyv && f.width == width_ && f.height == height_ &&
			    f.stride >= width_ * 2 && f.bytes >= size_t(f.stride) * (height_ - 1) + width_ * 2;
	if (i < 0 || !sizeOk) {
		(void)inner_.release(f);
		return i < 0 ? Status::error(-ENOBUFS, "yuyv->rgb camera: every RGB buffer is lent")
			     : Status::error(-EIO, "yuyv->rgb camera: frame is not the configured YUYV size");
	}
	v4l2::yuyvToRgb(f.data, width_, height_, f.stride, rgb_.data(i));
	if (Status s = inner_.release(f); !s)
		return s;
	out = f;
	out.data = rgb_.data(i);
	out.bytes = rgb_.bytes();
	out.stride = width_ * 3;
	out.format = hal::PixelFormat::Rgb24;
	out.bufferIndex = uint32_t(i);
	rgb_.setUse(i, hal::BufferPool::Use::Lent);
	converted_++;
	return Status::ok();
}

Status YuyvToRgbCamera::release(const hal::FrameBuffer &frame) { return rgb_.release(frame); }

} // namespace pirouette::firmware
