// SPDX-License-Identifier: Apache-2.0
#include "pirouette/v4l2/camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "pirouette/common/log.h"

namespace pirouette::v4l2 {

static_assert(kFourccRgb24 == V4L2_PIX_FMT_RGB24 && kFourccBgr24 == V4L2_PIX_FMT_BGR24 &&
	      kFourccYuyv == V4L2_PIX_FMT_YUYV);

namespace {

using hal::CameraState;
using hal::PixelFormat;

uint32_t toFourcc(PixelFormat f)
{
	switch (f) {
	case PixelFormat::Yuyv:
		return V4L2_PIX_FMT_YUYV;
	case PixelFormat::Grey:
		return V4L2_PIX_FMT_GREY;
	case PixelFormat::Mjpeg:
		return V4L2_PIX_FMT_MJPEG;
	case PixelFormat::Rgb24:
		return V4L2_PIX_FMT_RGB24;
	case PixelFormat::Bgr24:
		return V4L2_PIX_FMT_BGR24;
	}
	return 0;
}

const char *stateName(CameraState s)
{
	switch (s) {
	case CameraState::Closed:
		return "Closed";
	case CameraState::Opened:
		return "Opened";
	case CameraState::Configured:
		return "Configured";
	case CameraState::Streaming:
		return "Streaming";
	case CameraState::Recovering:
		return "Recovering";
	}
	return "?";
}

// v4l2-ctl's spelling of a control name: lower case, every run of other
// characters one '_', none at the ends ("Exposure Time, Absolute" ->
// "exposure_time_absolute"). Both spellings match.
void normaliseControlName(const char *in, size_t inSize, char *out, size_t outSize)
{
	size_t n = 0;
	bool pendingSep = false;
	for (size_t i = 0; i < inSize && in[i] && n + 2 < outSize; ++i) {
		unsigned char c = static_cast<unsigned char>(in[i]);
		bool alnum = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
		if (!alnum) {
			pendingSep = n > 0;
			continue;
		}
		if (pendingSep)
			out[n++] = '_';
		pendingSep = false;
		out[n++] = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
	}
	out[n] = '\0';
}

struct v4l2_buffer mmapBuffer(uint32_t index)
{
	struct v4l2_buffer b;
	std::memset(&b, 0, sizeof(b));
	b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	b.memory = V4L2_MEMORY_MMAP;
	b.index = index;
	return b;
}

int64_t timevalNs(const struct timeval &tv)
{
	return static_cast<int64_t>(tv.tv_sec) * 1000000000 + static_cast<int64_t>(tv.tv_usec) * 1000;
}

} // namespace

V4l2Camera::V4l2Camera(V4l2Io &io, hal::Clock &clock, const V4l2Options &options)
	: io_(io), clock_(clock), options_(options)
{
	options_.device[kMaxPath - 1] = '\0';
	options_.triggerControl[kMaxControlName - 1] = '\0';
	if (options_.device[0] == '/')
		std::snprintf(path_, sizeof(path_), "%s", options_.device);
	else
		std::snprintf(path_, sizeof(path_), "/dev/v4l/by-id/%s", options_.device);
	if (options_.maxConsecutiveEio == 0)
		options_.maxConsecutiveEio = 1;
}

V4l2Camera::~V4l2Camera() { close(); }

Status V4l2Camera::open()
{
	if (state_ != CameraState::Closed)
		return Status::error(-EBUSY, "v4l2: open() needs state Closed");
	Status s = openDevice();
	if (!s)
		return s;
	state_ = CameraState::Opened;
	return Status::ok();
}

Status V4l2Camera::openDevice()
{
	// Non-blocking: DQBUF must never sleep in the driver; we wait in poll()
	// with the caller's timeout instead.
	int fd = io_.open(path_, O_RDWR | O_NONBLOCK);
	if (fd < 0) {
		PLOG(Camera, Warn, "v4l2: cannot open %s: %s", path_, std::strerror(-fd));
		return Status::error(fd, "v4l2: cannot open device");
	}
	struct v4l2_capability cap;
	std::memset(&cap, 0, sizeof(cap));
	int r = io_.ioctl(fd, VIDIOC_QUERYCAP, &cap);
	if (r < 0) {
		io_.close(fd);
		return Status::error(r, "v4l2: VIDIOC_QUERYCAP failed (not a V4L2 device?)");
	}
	uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
	if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
		io_.close(fd);
		return Status::error(-ENOTTY, "v4l2: device has no single-planar video capture");
	}
	if (!(caps & V4L2_CAP_STREAMING)) {
		io_.close(fd);
		return Status::error(-ENOTTY, "v4l2: device has no streaming I/O");
	}
	fd_ = fd;
	caps_ = caps;
	PLOG(Camera, Info, "v4l2: opened %s (%s, driver %s)", path_, reinterpret_cast<const char *>(cap.card),
	     reinterpret_cast<const char *>(cap.driver));
	return Status::ok();
}

void V4l2Camera::close()
{
	teardown();
	state_ = CameraState::Closed;
}

void V4l2Camera::teardown()
{
	if (fd_ >= 0) {
		streamOff();
		freeBuffers();
		io_.close(fd_);
		fd_ = -1;
	} else {
		// Device vanished earlier: the mappings are still ours to drop.
		for (uint32_t i = 0; i < nBuffers_; ++i) {
			if (buffers_[i].data)
				io_.munmap(buffers_[i].data, buffers_[i].length);
			buffers_[i] = Buffer{};
		}
		nBuffers_ = 0;
	}
	lent_ = 0;
	++generation_;
}

int V4l2Camera::offeredFormats(uint32_t *fourccs, int max)
{
	if (fd_ < 0)
		return -EBADF;
	int n = 0;
	for (; n < max; ++n) {
		struct v4l2_fmtdesc d;
		std::memset(&d, 0, sizeof(d));
		d.index = static_cast<uint32_t>(n);
		d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		int r = io_.ioctl(fd_, VIDIOC_ENUM_FMT, &d);
		if (r == -EINVAL)
			break; // end of the list
		if (r < 0)
			return r;
		fourccs[n] = d.pixelformat;
	}
	return n;
}

FourccName fourccName(uint32_t fourcc)
{
	FourccName n{};
	for (int i = 0; i < 4; ++i) {
		const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
		n.text[i] = c >= 0x20 && c < 0x7f ? c : '?';
	}
	return n;
}

Status V4l2Camera::configure(const hal::CameraConfig &config)
{
	if (state_ == CameraState::Streaming || state_ == CameraState::Recovering)
		return Status::error(-EBUSY, "v4l2: configure() while streaming; stop() first");
	if (config.width < kMinWidth || config.height < kMinHeight || config.width > kMaxWidth ||
	    config.height > kMaxHeight)
		return Status::error(-EINVAL, "v4l2: size outside 320x240..1280x720");
	if (config.bufferCount < 2 || config.bufferCount > kMaxBuffers)
		return Status::error(-EINVAL, "v4l2: bufferCount outside 2..kMaxBuffers");
	if (config.fpsNum == 0 || config.fpsDen == 0)
		return Status::error(-EINVAL, "v4l2: frame rate must be a positive fraction");
	if (toFourcc(config.format) == 0)
		return Status::error(-EINVAL, "v4l2: unknown pixel format");
	if (state_ == CameraState::Closed) {
		Status s = open();
		if (!s)
			return s;
	}
	if (state_ == CameraState::Configured) {
		freeBuffers();
		state_ = CameraState::Opened;
	}
	config_ = config;
	Status s = setupAll();
	if (!s) {
		freeBuffers();
		return s;
	}
	configured_ = true;
	state_ = CameraState::Configured;
	return Status::ok();
}

Status V4l2Camera::setupAll()
{
	Status s = setupFormat();
	if (s)
		s = setupInterval();
	if (s)
		s = setupTrigger();
	if (s)
		s = setupBuffers();
	return s;
}

Status V4l2Camera::setupFormat()
{
	struct v4l2_format fmt;
	std::memset(&fmt, 0, sizeof(fmt));
	fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	fmt.fmt.pix.width = config_.width;
	fmt.fmt.pix.height = config_.height;
	fmt.fmt.pix.pixelformat = toFourcc(config_.format);
	fmt.fmt.pix.field = V4L2_FIELD_NONE;
	int r = io_.ioctl(fd_, VIDIOC_S_FMT, &fmt);
	if (r < 0)
		return Status::error(r, "v4l2: VIDIOC_S_FMT failed");
	// Drivers adjust rather than refuse: check what we got.
	if (fmt.fmt.pix.pixelformat != toFourcc(config_.format)) {
		PLOG(Camera, Error, "v4l2: %s does not offer the requested pixel format", path_);
		return Status::error(-EINVAL, "v4l2: pixel format not offered by the device");
	}
	if (fmt.fmt.pix.width != config_.width || fmt.fmt.pix.height != config_.height) {
		PLOG(Camera, Error, "v4l2: %s offers %ux%u, not %ux%u", path_, fmt.fmt.pix.width, fmt.fmt.pix.height,
		     config_.width, config_.height);
		return Status::error(-EINVAL, "v4l2: frame size not offered by the device");
	}
	pixFmt_ = fmt.fmt.pix.pixelformat;
	bytesPerLine_ = fmt.fmt.pix.bytesperline;
	sizeImage_ = fmt.fmt.pix.sizeimage;
	return Status::ok();
}

Status V4l2Camera::setupInterval()
{
	struct v4l2_streamparm parm;
	std::memset(&parm, 0, sizeof(parm));
	parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	// The interval is the inverse of the rate.
	parm.parm.capture.timeperframe.numerator = config_.fpsDen;
	parm.parm.capture.timeperframe.denominator = config_.fpsNum;
	int r = io_.ioctl(fd_, VIDIOC_S_PARM, &parm);
	if (r < 0 || !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
		// Not fatal: externally triggered sensors often have no interval control.
		PLOG(Camera, Warn, "v4l2: %s has no frame interval control", path_);
		intervalNum_ = config_.fpsDen;
		intervalDen_ = config_.fpsNum;
	} else {
		intervalNum_ = parm.parm.capture.timeperframe.numerator;
		intervalDen_ = parm.parm.capture.timeperframe.denominator;
		if (static_cast<uint64_t>(intervalNum_) * config_.fpsNum !=
		    static_cast<uint64_t>(intervalDen_) * config_.fpsDen)
			PLOG(Camera, Warn, "v4l2: %s runs at %u/%u s per frame, not %u/%u", path_, intervalNum_,
			     intervalDen_, config_.fpsDen, config_.fpsNum);
	}

	if (options_.exposureUs) {
		exposureNs_ = static_cast<int64_t>(options_.exposureUs) * 1000;
	} else {
		struct v4l2_control ctrl = { V4L2_CID_EXPOSURE_ABSOLUTE, 0 };
		if (io_.ioctl(fd_, VIDIOC_G_CTRL, &ctrl) >= 0 && ctrl.value > 0)
			exposureNs_ = static_cast<int64_t>(ctrl.value) * 100000; // 100 us units
		else
			exposureNs_ = 0;
	}
	return Status::ok();
}

int V4l2Camera::findControl(const char *wanted, uint32_t &id)
{
	char want[64], have[64];
	normaliseControlName(wanted, kMaxControlName, want, sizeof(want));
	struct v4l2_queryctrl q;
	std::memset(&q, 0, sizeof(q));
	q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
	// Bounded: a driver has far fewer controls than this.
	for (int n = 0; n < 1024; ++n) {
		int r = io_.ioctl(fd_, VIDIOC_QUERYCTRL, &q);
		if (r < 0)
			return r == -EINVAL ? -ENOENT : r;
		normaliseControlName(reinterpret_cast<const char *>(q.name), sizeof(q.name), have, sizeof(have));
		if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && std::strcmp(have, want) == 0) {
			id = q.id;
			return 0;
		}
		q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
	}
	return -ENOENT;
}

Status V4l2Camera::setupTrigger()
{
	bool external = config_.trigger == hal::TriggerMode::External;
	if (options_.triggerControl[0] == '\0') {
		if (external) {
			PLOG(Camera, Error, "v4l2: %s: external trigger asked but no trigger control configured",
			     path_);
			return Status::error(-ENOTSUP, "v4l2: external trigger needs a configured control name");
		}
		return Status::ok();
	}
	uint32_t id = 0;
	int r = findControl(options_.triggerControl, id);
	if (r < 0) {
		PLOG(Camera, Error, "v4l2: %s has no control named \"%s\"", path_, options_.triggerControl);
		return Status::error(r, "v4l2: trigger control not found on the device");
	}
	struct v4l2_control ctrl = { id, external ? options_.triggerOnValue : options_.triggerOffValue };
	r = io_.ioctl(fd_, VIDIOC_S_CTRL, &ctrl);
	if (r < 0)
		return Status::error(r, "v4l2: setting the trigger control failed");
	return Status::ok();
}

Status V4l2Camera::setupBuffers()
{
	struct v4l2_requestbuffers req;
	std::memset(&req, 0, sizeof(req));
	req.count = config_.bufferCount;
	req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	req.memory = V4L2_MEMORY_MMAP;
	int r = io_.ioctl(fd_, VIDIOC_REQBUFS, &req);
	if (r < 0)
		return Status::error(r, "v4l2: VIDIOC_REQBUFS failed");
	if (req.count < 2 || req.count > kMaxBuffers) {
		PLOG(Camera, Error, "v4l2: %s granted %u buffers", path_, req.count);
		nBuffers_ = req.count > kMaxBuffers ? kMaxBuffers : req.count;
		return Status::error(-ENOMEM, "v4l2: driver granted too few or too many buffers");
	}
	nBuffers_ = req.count;
	for (uint32_t i = 0; i < nBuffers_; ++i) {
		struct v4l2_buffer b = mmapBuffer(i);
		r = io_.ioctl(fd_, VIDIOC_QUERYBUF, &b);
		if (r < 0)
			return Status::error(r, "v4l2: VIDIOC_QUERYBUF failed");
		void *p = io_.mmap(b.length, fd_, static_cast<off_t>(b.m.offset));
		if (!p)
			return Status::error(-ENOMEM, "v4l2: mmap of a driver buffer failed");
		buffers_[i].data = p;
		buffers_[i].length = b.length;
		buffers_[i].lent = false;
	}
	return Status::ok();
}

void V4l2Camera::freeBuffers()
{
	for (uint32_t i = 0; i < nBuffers_; ++i) {
		if (buffers_[i].data)
			io_.munmap(buffers_[i].data, buffers_[i].length);
		buffers_[i] = Buffer{};
	}
	if (nBuffers_ && fd_ >= 0) {
		struct v4l2_requestbuffers req;
		std::memset(&req, 0, sizeof(req));
		req.count = 0; // frees the driver's buffers
		req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		req.memory = V4L2_MEMORY_MMAP;
		io_.ioctl(fd_, VIDIOC_REQBUFS, &req);
	}
	nBuffers_ = 0;
	lent_ = 0;
}

Status V4l2Camera::streamOn()
{
	for (uint32_t i = 0; i < nBuffers_; ++i) {
		struct v4l2_buffer b = mmapBuffer(i);
		int r = io_.ioctl(fd_, VIDIOC_QBUF, &b);
		if (r < 0)
			return Status::error(r, "v4l2: VIDIOC_QBUF failed");
		buffers_[i].lent = false;
	}
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	int r = io_.ioctl(fd_, VIDIOC_STREAMON, &type);
	if (r < 0)
		return Status::error(r, "v4l2: VIDIOC_STREAMON failed");
	haveSeq_ = false;
	consecutiveEio_ = 0;
	return Status::ok();
}

void V4l2Camera::streamOff()
{
	if (fd_ < 0)
		return;
	// STREAMOFF also dequeues every buffer in the driver.
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	io_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
}

Status V4l2Camera::start()
{
	if (state_ != CameraState::Configured)
		return Status::error(-EBUSY, "v4l2: start() needs state Configured");
	Status s = streamOn();
	if (!s) {
		streamOff();
		return s;
	}
	lent_ = 0;
	state_ = CameraState::Streaming;
	return Status::ok();
}

Status V4l2Camera::stop()
{
	if (state_ == CameraState::Recovering) {
		// The device may be gone: drop it entirely; start() is not possible
		// until a configure() reopens it.
		teardown();
		state_ = CameraState::Closed;
		return Status::ok();
	}
	if (state_ != CameraState::Streaming)
		return Status::error(-EBUSY, "v4l2: stop() needs state Streaming");
	streamOff();
	for (uint32_t i = 0; i < nBuffers_; ++i)
		buffers_[i].lent = false;
	lent_ = 0;
	++generation_;
	state_ = CameraState::Configured;
	return Status::ok();
}

Status V4l2Camera::enterRecovering(int err, const char *why)
{
	PLOG(Camera, Warn, "v4l2: %s: %s (%s), recovering", path_, why, std::strerror(-err));
	state_ = CameraState::Recovering;
	nextReopenNs_ = clock_.nowNs(); // first attempt at the next call
	if (fd_ >= 0) {
		// Release the driver now; the mappings stay until every lent
		// buffer is back (the caller may still be reading one).
		streamOff();
		if (lent_ == 0) {
			freeBuffers();
		}
		io_.close(fd_);
		fd_ = -1;
	}
	return Status::error(err, why);
}

Status V4l2Camera::tryRecover()
{
	int64_t now = clock_.nowNs();
	if (lent_ > 0)
		return Status::error(-ENODEV, "v4l2: recovering, waiting for lent buffers");
	if (now < nextReopenNs_)
		return Status::error(-ENODEV, "v4l2: recovering, device not back yet");
	teardown();
	nextReopenNs_ = now + options_.reopenIntervalNs;
	Status s = openDevice();
	if (s) {
		s = setupAll();
		if (s)
			s = streamOn();
		if (!s)
			teardown();
	}
	if (!s) {
		++stats_.failedReopens;
		return Status::error(-ENODEV, "v4l2: recovering, device not back yet");
	}
	++stats_.recoveries;
	gapPending_ = true; // frames were certainly lost meanwhile
	state_ = CameraState::Streaming;
	PLOG(Camera, Info, "v4l2: %s is back", path_);
	return Status::ok();
}

Status V4l2Camera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	if (state_ == CameraState::Recovering) {
		Status s = tryRecover();
		if (!s)
			return s;
	}
	if (state_ != CameraState::Streaming) {
		PLOG(Camera, Debug, "v4l2: dequeue() in state %s", stateName(state_));
		return Status::error(-EBUSY, "v4l2: dequeue() needs state Streaming");
	}
	if (timeoutNs < 0)
		timeoutNs = 0;

	int rev = io_.poll(fd_, POLLIN, timeoutNs);
	if (rev < 0) {
		if (rev == -ENODEV)
			return ++stats_.deviceLost, enterRecovering(rev, "device gone");
		return Status::error(rev, "v4l2: poll failed");
	}
	if (rev == 0) {
		++stats_.timeouts;
		return Status::error(-EAGAIN, "v4l2: no frame before the timeout");
	}
	// POLLERR: not streaming any more or unplugged; DQBUF tells which.

	struct v4l2_buffer b = mmapBuffer(0);
	int r = io_.ioctl(fd_, VIDIOC_DQBUF, &b);
	if (r < 0) {
		switch (-r) {
		case EAGAIN:
			++stats_.timeouts;
			return Status::error(-EAGAIN, "v4l2: no frame before the timeout");
		case ENODEV:
			++stats_.deviceLost;
			return enterRecovering(r, "device gone");
		case EIO:
			++stats_.eio;
			if (++consecutiveEio_ >= options_.maxConsecutiveEio)
				return enterRecovering(r, "repeated EIO from DQBUF");
			return Status::error(-EIO, "v4l2: driver error on DQBUF");
		default:
			if (rev & POLLERR)
				return ++stats_.deviceLost, enterRecovering(-ENODEV, "poll error");
			return Status::error(r, "v4l2: VIDIOC_DQBUF failed");
		}
	}
	consecutiveEio_ = 0;
	if (b.index >= nBuffers_ || buffers_[b.index].lent) {
		// Should not happen; treat as a driver fault and restart.
		return enterRecovering(-EIO, "driver returned an invalid buffer index");
	}

	out = hal::FrameBuffer{};
	out.flags = hal::kFrameOk;
	// 64-bit sequence and gap detection (dropped frames).
	if (!haveSeq_) {
		seqBase_ = lastSeq64_ + (stats_.frames ? 1 : 0);
		out.sequence = seqBase_;
		haveSeq_ = true;
		if (gapPending_)
			out.flags |= hal::kFrameGapBefore;
		gapPending_ = false;
	} else {
		uint32_t delta = b.sequence - lastSeq_; // wraps correctly
		out.sequence = lastSeq64_ + delta;
		if (delta != 1) {
			out.flags |= hal::kFrameGapBefore;
			if (delta > 1)
				stats_.droppedFrames += delta - 1;
		}
	}
	lastSeq_ = b.sequence;
	lastSeq64_ = out.sequence;

	int64_t now = clock_.nowNs();
	bool monotonic = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
	int64_t ts = monotonic ? timevalNs(b.timestamp) : now;
	// Mid-exposure estimate: start-of-exposure stamps are half an exposure
	// early; end-of-frame stamps (and our own dequeue time) are late by the
	// readout plus half an exposure.
	if (monotonic && (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE)
		out.exposureMidNs = ts + exposureNs_ / 2;
	else
		out.exposureMidNs = ts - static_cast<int64_t>(options_.readoutUs) * 1000 - exposureNs_ / 2;
	out.dequeueNs = now;
	if (b.flags & V4L2_BUF_FLAG_ERROR) {
		out.flags |= hal::kFrameCorrupt;
		++stats_.corruptFrames;
	}

	Buffer &buf = buffers_[b.index];
	buf.lent = true;
	++lent_;
	out.data = static_cast<const uint8_t *>(buf.data);
	out.bytes = b.bytesused ? b.bytesused : buf.length;
	out.width = config_.width;
	out.height = config_.height;
	out.stride = pixFmt_ == V4L2_PIX_FMT_MJPEG ? 0 : bytesPerLine_;
	out.format = config_.format;
	out.camera = options_.cameraIndex;
	out.bufferIndex = (generation_ << 8) | b.index;
	++stats_.frames;
	return Status::ok();
}

Status V4l2Camera::release(const hal::FrameBuffer &frame)
{
	uint32_t index = frame.bufferIndex & 0xff;
	uint32_t gen = frame.bufferIndex >> 8;
	if (gen != (generation_ & 0xffffff)) {
		// Lent before a stop or a recovery: the buffer is no longer queued
		// in the driver and its slot may be reused; nothing to give back.
		return Status::ok();
	}
	if (state_ == CameraState::Recovering) {
		if (index < nBuffers_ && buffers_[index].lent) {
			buffers_[index].lent = false;
			--lent_;
		}
		return Status::ok();
	}
	if (state_ != CameraState::Streaming)
		return Status::error(-EBUSY, "v4l2: release() needs state Streaming");
	if (index >= nBuffers_ || !buffers_[index].lent)
		return Status::error(-EINVAL, "v4l2: release() of a buffer that is not lent");
	buffers_[index].lent = false;
	--lent_;
	struct v4l2_buffer b = mmapBuffer(index);
	int r = io_.ioctl(fd_, VIDIOC_QBUF, &b);
	if (r < 0) {
		if (r == -ENODEV) {
			++stats_.deviceLost;
			return enterRecovering(r, "device gone");
		}
		return Status::error(r, "v4l2: VIDIOC_QBUF failed");
	}
	return Status::ok();
}

} // namespace pirouette::v4l2
