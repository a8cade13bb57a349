// SPDX-License-Identifier: Apache-2.0
#include "pirouette/libcam/camera.h"

#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <vector>

#include <libcamera/camera.h>
#include <libcamera/control_ids.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include "pirouette/common/log.h"

#include "manager_impl.h"

namespace pirouette::libcam {

namespace lc = ::libcamera;
using hal::CameraState;
using hal::PixelFormat;

namespace {

lc::PixelFormat toLibcamera(PixelFormat f)
{
	switch (f) {
	case PixelFormat::Yuyv:
		return lc::formats::YUYV;
	case PixelFormat::Grey:
		return lc::formats::R8;
	case PixelFormat::Mjpeg:
		return lc::formats::MJPEG;
	// DRM fourcc naming: libcamera's BGR888 is R, G, B in memory order.
	case PixelFormat::Rgb24:
		return lc::formats::BGR888;
	case PixelFormat::Bgr24:
		return lc::formats::RGB888;
	}
	return lc::PixelFormat();
}

} // namespace

struct LibcameraCamera::Impl {
	Impl(Manager &m, hal::Clock &c, const LibcameraOptions &o) : manager(m), clock(c), options(o)
	{
		options.cameraId[kMaxCameraId - 1] = '\0';
		std::snprintf(name, sizeof(name), "libcamera:%s", options.cameraId[0] ? options.cameraId : "<first>");
	}

	struct Mapping {
		void *base = nullptr;
		size_t mapLength = 0;
		const uint8_t *data = nullptr;
		size_t length = 0;
	};

	Manager &manager;
	hal::Clock &clock;
	LibcameraOptions options;
	char name[kMaxCameraId + 16] = {};

	std::atomic<CameraState> state{ CameraState::Closed };
	hal::CameraConfig config{};
	std::shared_ptr<lc::Camera> camera;
	std::unique_ptr<lc::CameraConfiguration> cameraConfig;
	std::unique_ptr<lc::FrameBufferAllocator> allocator;
	lc::Stream *stream = nullptr;
	uint32_t stride = 0;
	std::vector<std::unique_ptr<lc::Request>> requests; // created once
	std::array<Mapping, kMaxBuffers> maps{};
	std::array<bool, kMaxBuffers> lent{};
	uint32_t nBuffers = 0;
	uint32_t generation = 0;

	// Completed requests, filled by libcamera's thread.
	std::mutex lock;
	std::condition_variable cv;
	std::array<lc::Request *, kMaxBuffers> done{};
	uint32_t doneHead = 0, doneCount = 0;
	bool disconnected = false;
	bool stopping = false;

	bool running = false; // Camera::start() done, stop() not yet
	bool gapPending = false;
	int64_t nextRetryNs = 0;
	bool haveSeq = false;
	uint32_t lastSeq = 0;
	uint64_t seq64 = 0;
	LibcameraStats stats{};

	void requestCompleted(lc::Request *r)
	{
		std::lock_guard<std::mutex> g(lock);
		if (r->status() == lc::Request::RequestCancelled || stopping) {
			++stats.cancelled;
			return;
		}
		if (doneCount == kMaxBuffers) {
			++stats.queueOverflows; // cannot happen: one slot per request
			return;
		}
		done[(doneHead + doneCount) % kMaxBuffers] = r;
		++doneCount;
		cv.notify_one();
	}

	void cameraDisconnected()
	{
		std::lock_guard<std::mutex> g(lock);
		disconnected = true;
		cv.notify_one();
	}

	void unmapAll()
	{
		for (uint32_t i = 0; i < nBuffers; ++i)
			if (maps[i].base)
				::munmap(maps[i].base, maps[i].mapLength);
		maps = {};
		nBuffers = 0;
	}

	void releaseCamera()
	{
		if (camera) {
			if (running) {
				{
					std::lock_guard<std::mutex> g(lock);
					stopping = true;
				}
				camera->stop();
				running = false;
			}
			camera->requestCompleted.disconnect(this);
			camera->disconnected.disconnect(this);
			requests.clear();
			unmapAll();
			allocator.reset();
			cameraConfig.reset();
			camera->release();
			camera.reset();
		}
		stream = nullptr;
		doneCount = 0;
		doneHead = 0;
		lent = {};
		++generation;
	}

	Status acquire()
	{
		if (!manager.started())
			return Status::error(-ENODEV, "libcamera: camera manager not started");
		lc::CameraManager &cm = *manager.impl()->cm;
		if (options.cameraId[0]) {
			camera = cm.get(options.cameraId);
			if (!camera) {
				PLOG(Camera, Error, "libcamera: no camera with id \"%s\" (%zu present)",
				     options.cameraId, cm.cameras().size());
				return Status::error(-ENODEV, "libcamera: no camera with that id");
			}
		} else {
			auto cams = cm.cameras();
			if (cams.empty()) {
				PLOG(Camera, Error, "libcamera: no cameras found");
				return Status::error(-ENODEV, "libcamera: no cameras found");
			}
			camera = cams.front();
		}
		if (camera->acquire() < 0) {
			camera.reset();
			return Status::error(-EBUSY, "libcamera: camera is in use by another process");
		}
		camera->requestCompleted.connect(this, &Impl::requestCompleted);
		camera->disconnected.connect(this, &Impl::cameraDisconnected);
		disconnected = false;
		return Status::ok();
	}

	Status startStreaming()
	{
		lc::ControlList controls(lc::controls::controls);
		int64_t frameUs = static_cast<int64_t>(1000000ull * config.fpsDen / config.fpsNum);
		int64_t limits[2] = { frameUs, frameUs };
		controls.set(lc::controls::FrameDurationLimits, lc::Span<const int64_t, 2>(limits));
		{
			std::lock_guard<std::mutex> g(lock);
			doneCount = 0;
			doneHead = 0;
			stopping = false;
		}
		if (camera->start(&controls) < 0)
			return Status::error(-EIO, "libcamera: Camera::start failed");
		running = true;
		for (auto &r : requests) {
			if (camera->queueRequest(r.get()) < 0) {
				{
					std::lock_guard<std::mutex> g(lock);
					stopping = true;
				}
				camera->stop();
				running = false;
				return Status::error(-EIO, "libcamera: queueRequest failed");
			}
		}
		lent = {};
		haveSeq = false;
		return Status::ok();
	}

	// Called from dequeue() in Recovering: find the camera again and restart.
	Status recover()
	{
		for (uint32_t i = 0; i < nBuffers; ++i)
			if (lent[i])
				return Status::error(-ENODEV, "libcamera: camera gone, waiting for lent frames");
		int64_t now = clock.nowNs();
		if (now < nextRetryNs)
			return Status::error(-ENODEV, "libcamera: camera gone");
		nextRetryNs = now + options.reopenIntervalNs;
		releaseCamera();
		Status s = acquire();
		if (s)
			s = setup();
		if (s)
			s = startStreaming();
		if (!s) {
			releaseCamera();
			return Status::error(-ENODEV, "libcamera: camera gone");
		}
		{
			std::lock_guard<std::mutex> g(lock);
			++stats.recoveries;
		}
		gapPending = true;
		state = CameraState::Streaming;
		PLOG(Camera, Info, "libcamera: %s is back", name);
		return Status::ok();
	}

	Status setup()
	{
		cameraConfig = camera->generateConfiguration({ lc::StreamRole::VideoRecording });
		if (!cameraConfig || cameraConfig->size() == 0)
			return Status::error(-EINVAL, "libcamera: camera offers no video stream");
		lc::StreamConfiguration &sc = cameraConfig->at(0);
		lc::PixelFormat want = toLibcamera(config.format);
		sc.pixelFormat = want;
		sc.size = lc::Size(config.width, config.height);
		sc.bufferCount = config.bufferCount;
		lc::CameraConfiguration::Status v = cameraConfig->validate();
		if (v == lc::CameraConfiguration::Invalid)
			return Status::error(-EINVAL, "libcamera: configuration invalid");
		if (sc.pixelFormat != want || sc.size.width != config.width || sc.size.height != config.height) {
			PLOG(Camera, Error, "libcamera: %s offers %s, not the requested format/size", name,
			     sc.toString().c_str());
			return Status::error(-EINVAL, "libcamera: format or size not offered");
		}
		if (camera->configure(cameraConfig.get()) < 0)
			return Status::error(-EIO, "libcamera: Camera::configure failed");
		stream = sc.stream();
		stride = sc.stride;

		allocator = std::make_unique<lc::FrameBufferAllocator>(camera);
		int n = allocator->allocate(stream);
		if (n < 2 || static_cast<uint32_t>(n) > kMaxBuffers)
			return Status::error(-ENOMEM, "libcamera: buffer allocation gave too few or too many");
		const auto &buffers = allocator->buffers(stream);
		long page = ::sysconf(_SC_PAGESIZE);
		for (uint32_t i = 0; i < static_cast<uint32_t>(n); ++i) {
			lc::FrameBuffer *fb = buffers[i].get();
			if (fb->planes().size() != 1)
				return Status::error(-ENOTSUP, "libcamera: only single-plane formats are supported");
			const lc::FrameBuffer::Plane &p = fb->planes()[0];
			size_t aligned = p.offset & ~static_cast<size_t>(page - 1);
			size_t mapLen = p.length + (p.offset - aligned);
			void *base =
				::mmap(nullptr, mapLen, PROT_READ, MAP_SHARED, p.fd.get(), static_cast<off_t>(aligned));
			if (base == MAP_FAILED)
				return Status::error(-errno, "libcamera: mmap of a frame buffer failed");
			maps[i] = { base, mapLen, static_cast<const uint8_t *>(base) + (p.offset - aligned), p.length };
			std::unique_ptr<lc::Request> req = camera->createRequest(i);
			if (!req || req->addBuffer(stream, fb) < 0)
				return Status::error(-ENOMEM, "libcamera: cannot create a request");
			requests.push_back(std::move(req));
			nBuffers = i + 1;
		}
		return Status::ok();
	}
};

LibcameraCamera::LibcameraCamera(Manager &manager, hal::Clock &clock, const LibcameraOptions &options)
	: impl_(std::make_unique<Impl>(manager, clock, options))
{
}

LibcameraCamera::~LibcameraCamera() { close(); }

const char *LibcameraCamera::name() const { return impl_->name; }

CameraState LibcameraCamera::state() const { return impl_->state; }

LibcameraStats LibcameraCamera::stats() const
{
	std::lock_guard<std::mutex> g(impl_->lock);
	return impl_->stats;
}

void LibcameraCamera::close()
{
	impl_->releaseCamera();
	impl_->state = CameraState::Closed;
}

Status LibcameraCamera::configure(const hal::CameraConfig &config)
{
	Impl &d = *impl_;
	if (d.state == CameraState::Streaming || d.state == CameraState::Recovering)
		return Status::error(-EBUSY, "libcamera: configure() while streaming; stop() first");
	if (config.bufferCount < 2 || config.bufferCount > kMaxBuffers)
		return Status::error(-EINVAL, "libcamera: bufferCount outside 2..kMaxBuffers");
	if (config.width == 0 || config.height == 0 || config.fpsNum == 0 || config.fpsDen == 0)
		return Status::error(-EINVAL, "libcamera: size and rate must be positive");
	d.releaseCamera();
	d.config = config;
	Status s = d.acquire();
	if (s)
		s = d.setup();
	if (!s) {
		d.releaseCamera();
		d.state = CameraState::Closed;
		return s;
	}
	if (config.trigger == hal::TriggerMode::External)
		// libcamera 0.0.3 has no trigger control: the sensor's trigger mode
		// is set outside libcamera (see docs/hardware.md).
		PLOG(Camera, Warn, "libcamera: %s: external trigger must be enabled on the sensor driver", d.name);
	d.state = CameraState::Configured;
	return Status::ok();
}

Status LibcameraCamera::start()
{
	Impl &d = *impl_;
	if (d.state != CameraState::Configured)
		return Status::error(-EBUSY, "libcamera: start() needs state Configured");
	Status s = d.startStreaming();
	if (!s)
		return s;
	d.state = CameraState::Streaming;
	return Status::ok();
}

Status LibcameraCamera::stop()
{
	Impl &d = *impl_;
	if (d.state == CameraState::Recovering) {
		close();
		return Status::ok();
	}
	if (d.state != CameraState::Streaming)
		return Status::error(-EBUSY, "libcamera: stop() needs state Streaming");
	{
		std::lock_guard<std::mutex> g(d.lock);
		d.stopping = true;
	}
	d.camera->stop(); // completes every queued request as cancelled
	d.running = false;
	{
		std::lock_guard<std::mutex> g(d.lock);
		d.doneCount = 0;
	}
	for (auto &r : d.requests)
		r->reuse(lc::Request::ReuseBuffers);
	++d.generation;
	d.state = CameraState::Configured;
	return Status::ok();
}

Status LibcameraCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	Impl &d = *impl_;
	if (d.state == CameraState::Recovering) {
		Status s = d.recover();
		if (!s)
			return s;
	}
	if (d.state != CameraState::Streaming)
		return Status::error(-EBUSY, "libcamera: dequeue() needs state Streaming");
	lc::Request *r = nullptr;
	{
		std::unique_lock<std::mutex> g(d.lock);
		d.cv.wait_for(g, std::chrono::nanoseconds(timeoutNs > 0 ? timeoutNs : 0),
			      [&] { return d.doneCount > 0 || d.disconnected; });
		if (d.disconnected) {
			g.unlock();
			PLOG(Camera, Warn, "libcamera: %s disconnected", d.name);
			d.state = CameraState::Recovering;
			d.nextRetryNs = d.clock.nowNs();
			return Status::error(-ENODEV, "libcamera: camera gone");
		}
		if (d.doneCount == 0) {
			++d.stats.timeouts;
			return Status::error(-EAGAIN, "libcamera: no frame before the timeout");
		}
		r = d.done[d.doneHead];
		d.doneHead = (d.doneHead + 1) % kMaxBuffers;
		--d.doneCount;
	}
	uint32_t index = static_cast<uint32_t>(r->cookie());
	lc::FrameBuffer *fb = r->buffers().begin()->second;
	const lc::FrameMetadata &md = fb->metadata();

	out = hal::FrameBuffer{};
	uint32_t seq = md.sequence;
	if (!d.haveSeq) {
		d.haveSeq = true;
		out.sequence = d.seq64 + (d.stats.frames ? 1 : 0);
		if (d.gapPending)
			out.flags |= hal::kFrameGapBefore;
		d.gapPending = false;
	} else {
		uint32_t delta = seq - d.lastSeq;
		out.sequence = d.seq64 + delta;
		if (delta != 1) {
			out.flags |= hal::kFrameGapBefore;
			if (delta > 1)
				d.stats.droppedFrames += delta - 1;
		}
	}
	d.lastSeq = seq;
	d.seq64 = out.sequence;

	// SensorTimestamp: start of exposure of the first line (CLOCK_MONOTONIC
	// in practice: it comes from the V4L2 buffer timestamp).
	int64_t ts = static_cast<int64_t>(md.timestamp);
	auto sensorTs = r->metadata().get(lc::controls::SensorTimestamp);
	if (sensorTs)
		ts = *sensorTs;
	int64_t exposureNs = static_cast<int64_t>(d.options.exposureUs) * 1000;
	auto exposure = r->metadata().get(lc::controls::ExposureTime);
	if (exposure)
		exposureNs = static_cast<int64_t>(*exposure) * 1000;
	out.exposureMidNs = ts + exposureNs / 2;
	out.dequeueNs = d.clock.nowNs();
	if (md.status != lc::FrameMetadata::FrameSuccess)
		out.flags |= hal::kFrameCorrupt;

	const Impl::Mapping &m = d.maps[index];
	out.data = m.data;
	out.bytes = !md.planes().empty() ? md.planes()[0].bytesused : m.length;
	out.width = d.config.width;
	out.height = d.config.height;
	out.stride = d.config.format == PixelFormat::Mjpeg ? 0 : d.stride;
	out.format = d.config.format;
	out.camera = d.options.cameraIndex;
	out.bufferIndex = (d.generation << 8) | index;
	d.lent[index] = true;
	{
		std::lock_guard<std::mutex> g(d.lock);
		++d.stats.frames;
	}
	return Status::ok();
}

Status LibcameraCamera::release(const hal::FrameBuffer &frame)
{
	Impl &d = *impl_;
	uint32_t index = frame.bufferIndex & 0xff;
	if ((frame.bufferIndex >> 8) != (d.generation & 0xffffff))
		return Status::ok(); // lent before a stop: nothing to requeue
	if (d.state == CameraState::Recovering) {
		if (index < d.nBuffers)
			d.lent[index] = false; // the mapping may go now
		return Status::ok();
	}
	if (d.state != CameraState::Streaming)
		return Status::error(-EBUSY, "libcamera: release() needs state Streaming");
	if (index >= d.nBuffers || !d.lent[index])
		return Status::error(-EINVAL, "libcamera: release() of a buffer that is not lent");
	d.lent[index] = false;
	lc::Request *r = d.requests[index].get();
	r->reuse(lc::Request::ReuseBuffers);
	if (d.camera->queueRequest(r) < 0)
		return Status::error(-EIO, "libcamera: queueRequest failed");
	return Status::ok();
}

} // namespace pirouette::libcam
