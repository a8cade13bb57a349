// SPDX-License-Identifier: Apache-2.0
#include "fake_v4l2_device.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace pirouette::v4l2::test {

namespace {
constexpr uint32_t kOffsetStep = 0x100000;
}

FakeV4l2Device::FakeV4l2Device()
{
	formats = { V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_MJPEG };
	sizes = { { 320, 240 }, { 640, 480 }, { 1280, 720 } };
	controls[V4L2_CID_BRIGHTNESS] = { "Brightness", 128, 0, 255 };
	controls[V4L2_CID_EXPOSURE_ABSOLUTE] = { "Exposure Time, Absolute", 50, 1, 5000 }; // 5 ms
	controls[V4L2_CID_USER_BASE + 0x1090] = { "Trigger Mode", 0, 0, 1 };
	queued_.reserve(64);
	done_.reserve(64);
}

int FakeV4l2Device::open(const char *path, int)
{
	if (unplugged)
		return -ENOENT;
	if (std::find(paths.begin(), paths.end(), path) == paths.end())
		return -ENOENT;
	++openCount;
	++openFds;
	return nextFd_++;
}

int FakeV4l2Device::close(int)
{
	--openFds;
	// Closing the last handle stops streaming and frees the buffers.
	streaming = false;
	queued_.clear();
	done_.clear();
	// Like the kernel's refcounted vb2 buffers: memory that is still mapped
	// stays valid after close, but the device itself is free again.
	for (auto &b : buffers_)
		zombies_.push_back(std::move(b.mem));
	buffers_.clear();
	return 0;
}

void *FakeV4l2Device::mmap(size_t length, int, off_t offset)
{
	if (unplugged)
		return nullptr;
	uint32_t index = static_cast<uint32_t>(offset / kOffsetStep);
	if (index >= buffers_.size() || length != buffers_[index].mem.size())
		return nullptr;
	++mapped;
	return buffers_[index].mem.data();
}

int FakeV4l2Device::munmap(void *, size_t)
{
	--mapped;
	return 0;
}

bool FakeV4l2Device::produce()
{
	if (queued_.empty())
		return false;
	uint32_t i = queued_.front();
	queued_.erase(queued_.begin());
	Buf &b = buffers_[i];
	sequence_ += skipSequence;
	skipSequence = 0;
	b.sequence = sequence_++;
	b.timestampNs = nextTimestampNs;
	nextTimestampNs += frameIntervalNs;
	b.error = nextBufferError;
	nextBufferError = false;
	b.bytesused = fmtFourcc == V4L2_PIX_FMT_MJPEG ? sizeImage_ / 3 : sizeImage_;
	std::memset(b.mem.data(), static_cast<int>(b.sequence & 0xff), b.mem.size());
	b.queued = false;
	done_.push_back(i);
	return true;
}

int FakeV4l2Device::poll(int, short, int64_t)
{
	if (unplugged)
		return POLLERR | POLLHUP;
	if (!streaming)
		return POLLERR;
	if (done_.empty() && autoProduce)
		produce();
	// The fake never sleeps: "timeout" returns at once.
	return done_.empty() ? 0 : POLLIN;
}

int FakeV4l2Device::ioctl(int, unsigned long request, void *arg)
{
	if (unplugged)
		return -ENODEV;
	auto f = failures_.find(request);
	if (f != failures_.end() && f->second.second > 0) {
		int err = f->second.first;
		if (--f->second.second == 0)
			failures_.erase(f);
		return -err;
	}
	return doIoctl(request, arg);
}

void FakeV4l2Device::setFormat(void *arg)
{
	auto *fmt = static_cast<struct v4l2_format *>(arg);
	auto &pix = fmt->fmt.pix;
	// Like real drivers: an unknown format becomes the first one offered, a
	// size becomes the nearest offered one.
	if (std::find(formats.begin(), formats.end(), pix.pixelformat) == formats.end())
		pix.pixelformat = formats.front();
	auto best = sizes.front();
	uint64_t bestD = UINT64_MAX;
	for (auto s : sizes) {
		int64_t dw = static_cast<int64_t>(s.first) - pix.width;
		int64_t dh = static_cast<int64_t>(s.second) - pix.height;
		uint64_t d = static_cast<uint64_t>(dw * dw + dh * dh);
		if (d < bestD)
			bestD = d, best = s;
	}
	pix.width = best.first;
	pix.height = best.second;
	pix.field = V4L2_FIELD_NONE;
	const bool rgb = pix.pixelformat == V4L2_PIX_FMT_RGB24 || pix.pixelformat == V4L2_PIX_FMT_BGR24;
	uint32_t bpp = pix.pixelformat == V4L2_PIX_FMT_GREY ? 1 : rgb ? 3 : 2;
	pix.bytesperline = pix.pixelformat == V4L2_PIX_FMT_MJPEG ? 0 : pix.width * bpp;
	pix.sizeimage = pix.width * pix.height * bpp;
	fmtFourcc = pix.pixelformat;
	fmtWidth = pix.width;
	fmtHeight = pix.height;
	bytesPerLine_ = pix.bytesperline;
	sizeImage_ = pix.sizeimage;
}

int FakeV4l2Device::doIoctl(unsigned long request, void *arg)
{
	switch (request) {
	case VIDIOC_QUERYCAP: {
		auto *cap = static_cast<struct v4l2_capability *>(arg);
		std::strcpy(reinterpret_cast<char *>(cap->driver), "fake");
		std::strcpy(reinterpret_cast<char *>(cap->card), "Fake V4L2 camera");
		cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | (hasStreaming ? V4L2_CAP_STREAMING : 0);
		cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
		return 0;
	}
	case VIDIOC_ENUM_FMT: {
		auto *d = static_cast<struct v4l2_fmtdesc *>(arg);
		if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= formats.size())
			return -EINVAL;
		d->pixelformat = formats[d->index];
		return 0;
	}
	case VIDIOC_S_FMT:
		if (!buffers_.empty())
			return -EBUSY;
		setFormat(arg);
		return 0;
	case VIDIOC_S_PARM: {
		auto *p = static_cast<struct v4l2_streamparm *>(arg);
		if (!hasTimePerFrame) {
			p->parm.capture.capability = 0;
			return 0;
		}
		p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
		auto &tpf = p->parm.capture.timeperframe;
		// Offers 15, 30 and 60 fps; anything else rounds to 30.
		if (!(tpf.numerator == 1 && (tpf.denominator == 15 || tpf.denominator == 30 || tpf.denominator == 60)))
			tpf = { 1, 30 };
		intervalNum = tpf.numerator;
		intervalDen = tpf.denominator;
		frameIntervalNs = 1'000'000LL * intervalNum / intervalDen * 1000;
		return 0;
	}
	case VIDIOC_QUERYCTRL: {
		auto *q = static_cast<struct v4l2_queryctrl *>(arg);
		uint32_t id = q->id;
		if (id & V4L2_CTRL_FLAG_NEXT_CTRL) {
			auto it = controls.upper_bound(id & ~V4L2_CTRL_FLAG_NEXT_CTRL);
			if ((id & ~V4L2_CTRL_FLAG_NEXT_CTRL) == 0)
				it = controls.begin();
			if (it == controls.end())
				return -EINVAL;
			id = it->first;
		}
		auto it = controls.find(id);
		if (it == controls.end())
			return -EINVAL;
		std::memset(q, 0, sizeof(*q));
		q->id = id;
		q->type = V4L2_CTRL_TYPE_INTEGER;
		std::strncpy(reinterpret_cast<char *>(q->name), it->second.name.c_str(), sizeof(q->name) - 1);
		q->minimum = it->second.min;
		q->maximum = it->second.max;
		q->step = 1;
		return 0;
	}
	case VIDIOC_G_CTRL:
	case VIDIOC_S_CTRL: {
		auto *c = static_cast<struct v4l2_control *>(arg);
		auto it = controls.find(c->id);
		if (it == controls.end())
			return -EINVAL;
		if (request == VIDIOC_G_CTRL) {
			c->value = it->second.value;
			return 0;
		}
		if (c->value < it->second.min || c->value > it->second.max)
			return -ERANGE;
		it->second.value = c->value;
		return 0;
	}
	case VIDIOC_REQBUFS: {
		auto *r = static_cast<struct v4l2_requestbuffers *>(arg);
		if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP)
			return -EINVAL;
		if (streaming || mapped > 0)
			return -EBUSY;
		buffers_.clear();
		queued_.clear();
		done_.clear();
		uint32_t n = std::min(r->count, maxBuffers);
		buffers_.resize(n);
		for (auto &b : buffers_)
			b.mem.assign(sizeImage_, 0);
		r->count = n;
		return 0;
	}
	case VIDIOC_QUERYBUF: {
		auto *b = static_cast<struct v4l2_buffer *>(arg);
		if (b->index >= buffers_.size())
			return -EINVAL;
		b->length = static_cast<uint32_t>(buffers_[b->index].mem.size());
		b->m.offset = b->index * kOffsetStep;
		return 0;
	}
	case VIDIOC_QBUF: {
		auto *b = static_cast<struct v4l2_buffer *>(arg);
		if (b->index >= buffers_.size() || buffers_[b->index].queued)
			return -EINVAL;
		if (std::find(done_.begin(), done_.end(), b->index) != done_.end())
			return -EINVAL;
		buffers_[b->index].queued = true;
		queued_.push_back(b->index);
		return 0;
	}
	case VIDIOC_DQBUF: {
		auto *b = static_cast<struct v4l2_buffer *>(arg);
		if (!streaming)
			return -EINVAL;
		if (done_.empty())
			return -EAGAIN;
		uint32_t i = done_.front();
		done_.erase(done_.begin());
		const Buf &buf = buffers_[i];
		b->index = i;
		b->bytesused = buf.bytesused;
		b->sequence = buf.sequence;
		b->timestamp.tv_sec = buf.timestampNs / 1000000000;
		b->timestamp.tv_usec = (buf.timestampNs % 1000000000) / 1000;
		b->flags = (monotonic ? V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC : V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN) |
			   (timestampSoe ? V4L2_BUF_FLAG_TSTAMP_SRC_SOE : V4L2_BUF_FLAG_TSTAMP_SRC_EOF) |
			   (buf.error ? V4L2_BUF_FLAG_ERROR : 0);
		return 0;
	}
	case VIDIOC_STREAMON:
		if (buffers_.empty())
			return -EINVAL;
		streaming = true;
		return 0;
	case VIDIOC_STREAMOFF:
		streaming = false;
		for (auto &b : buffers_)
			b.queued = false;
		queued_.clear();
		done_.clear();
		return 0;
	default:
		return -ENOTTY;
	}
}

} // namespace pirouette::v4l2::test
