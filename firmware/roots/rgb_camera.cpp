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
	slots_.assign(config.bufferCount, Slot{});
	for (Slot &s : slots_)
		s.rgb.resize(size_t(width_) * height_ * 3);
	return Status::ok();
}

Status YuyvToRgbCamera::start()
{
	for (Slot &s : slots_)
		s.lent = false;
	return inner_.start();
}

Status YuyvToRgbCamera::stop()
{
	for (Slot &s : slots_)
		s.lent = false;
	return inner_.stop();
}

Status YuyvToRgbCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	hal::FrameBuffer f;
	if (Status s = inner_.dequeue(f, timeoutNs); !s)
		return s;
	size_t i = 0;
	while (i < slots_.size() && slots_[i].lent)
		++i;
	const bool sizeOk = f.format == hal::PixelFormat::Yuyv && f.width == width_ && f.height == height_ &&
			    f.stride >= width_ * 2 && f.bytes >= size_t(f.stride) * (height_ - 1) + width_ * 2;
	if (i == slots_.size() || !sizeOk) {
		(void)inner_.release(f);
		return i == slots_.size()
			       ? Status::error(-ENOBUFS, "yuyv->rgb camera: every RGB buffer is lent")
			       : Status::error(-EIO, "yuyv->rgb camera: frame is not the configured YUYV size");
	}
	Slot &slot = slots_[i];
	v4l2::yuyvToRgb(f.data, width_, height_, f.stride, slot.rgb.data());
	if (Status s = inner_.release(f); !s)
		return s;
	out = f;
	out.data = slot.rgb.data();
	out.bytes = slot.rgb.size();
	out.stride = width_ * 3;
	out.format = hal::PixelFormat::Rgb24;
	out.bufferIndex = uint32_t(i);
	slot.lent = true;
	converted_++;
	return Status::ok();
}

Status YuyvToRgbCamera::release(const hal::FrameBuffer &frame)
{
	if (frame.bufferIndex >= slots_.size() || !slots_[frame.bufferIndex].lent)
		return Status::error(-EINVAL, "yuyv->rgb camera: release of a buffer that is not lent");
	slots_[frame.bufferIndex].lent = false;
	return Status::ok();
}

} // namespace pirouette::firmware
