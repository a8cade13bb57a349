// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <memory>

#include "pirouette/common/status.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"

// Namespace pirouette::libcam, not ...::libcamera, so it never shadows the
// library's own ::libcamera namespace.
namespace pirouette::libcam {

inline constexpr uint32_t kMaxBuffers = 8;
inline constexpr size_t kMaxCameraId = 128;

// libcamera allows one CameraManager per process: the composition root owns
// this and hands it to every LibcameraCamera.
class Manager
{
public:
	Manager();
	~Manager();
	Manager(const Manager &) = delete;
	Manager &operator=(const Manager &) = delete;
	Status start();
	void stop();
	bool started() const;
	uint32_t cameraCount() const;
	// Copies camera i's id into buf (NUL-terminated); false if i is out of range.
	bool cameraId(uint32_t i, char *buf, size_t size) const;

	struct Impl;
	Impl *impl() const { return impl_.get(); }

private:
	std::unique_ptr<Impl> impl_;
};

struct LibcameraOptions {
	// libcamera camera id (see `cam --list`, e.g.
	// "/base/soc/i2c0mux/i2c@1/ov9281@60"); empty = the first camera.
	char cameraId[kMaxCameraId] = "";
	uint32_t cameraIndex = 0; // index in the rig, copied into every FrameBuffer
	// Exposure for the mid-exposure estimate when the request metadata has no
	// ExposureTime; 0 = assume the sensor timestamp is mid-exposure.
	uint32_t exposureUs = 0;
	// After an unplug: how often dequeue() tries to find and restart the camera.
	int64_t reopenIntervalNs = 1'000'000'000;
};

struct LibcameraStats {
	uint64_t frames = 0;
	uint64_t droppedFrames = 0; // sequence gaps
	uint64_t cancelled = 0;     // requests completed as cancelled
	uint64_t timeouts = 0;
	uint64_t queueOverflows = 0;
	uint64_t recoveries = 0;
};

// A libcamera camera behind hal::Camera. Buffers are allocated once in
// configure() (FrameBufferAllocator) and mmap'ed, requests are created once
// and recycled in release(); completed requests go from libcamera's thread to
// a bounded queue that dequeue() waits on with the caller's timeout.
// States: Closed -configure()-> Configured (acquired) -start()-> Streaming;
// camera unplugged -> Recovering: dequeue() returns -ENODEV and, once every
// lent frame is back, re-acquires and restarts the camera (same id) every
// reopenIntervalNs until it is there again.
class LibcameraCamera final : public hal::Camera
{
public:
	LibcameraCamera(Manager &manager, hal::Clock &clock, const LibcameraOptions &options);
	~LibcameraCamera() override;
	LibcameraCamera(const LibcameraCamera &) = delete;
	LibcameraCamera &operator=(const LibcameraCamera &) = delete;

	const char *name() const override;
	hal::CameraState state() const override;
	Status configure(const hal::CameraConfig &config) override;
	Status start() override;
	Status stop() override;
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;
	Status release(const hal::FrameBuffer &frame) override;
	void close();
	LibcameraStats stats() const;

	struct Impl;

private:
	std::unique_ptr<Impl> impl_;
};

} // namespace pirouette::libcam
