// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::hal {

enum class PixelFormat : uint8_t { Rgb24, Bgr24, Yuyv, Grey, Mjpeg };

enum class TriggerMode : uint8_t {
	FreeRun,  // the sensor runs on its own clock at the configured rate
	External, // one exposure per edge on the trigger input
};

struct CameraConfig {
	uint32_t width = 320;
	uint32_t height = 240;
	PixelFormat format = PixelFormat::Rgb24;
	uint32_t fpsNum = 30; // frame rate as a fraction (V4L2 uses the interval)
	uint32_t fpsDen = 1;
	TriggerMode trigger = TriggerMode::External;
	uint32_t bufferCount = 4; // driver-side buffers, allocated in configure()
};

enum class CameraState : uint8_t { Closed, Opened, Configured, Streaming, Recovering };

enum FrameFlags : uint32_t {
	kFrameOk = 0,
	kFrameLate = 1u << 0,      // arrived after its set's deadline
	kFrameGapBefore = 1u << 1, // sequence gap: one or more frames were dropped before it
	kFrameCorrupt = 1u << 2,   // driver flagged an error in the buffer
};

// A filled driver buffer, lent to the caller until release(). Zero-copy: `data`
// points into the backend's (mmap'ed or preallocated) buffer.
struct FrameBuffer {
	const uint8_t *data = nullptr;
	size_t bytes = 0;
	uint32_t width = 0;
	uint32_t height = 0;
	uint32_t stride = 0; // bytes per row
	PixelFormat format = PixelFormat::Rgb24;
	uint32_t camera = 0;       // index in the rig
	uint32_t bufferIndex = 0;  // backend's buffer slot, for release()
	uint64_t sequence = 0;     // the camera's own frame counter
	uint64_t triggerSeq = 0;   // the trigger pulse that exposed this frame
	int64_t exposureMidNs = 0; // mid-exposure time, Clock time base
	int64_t dequeueNs = 0;     // when the frame loop got it, Clock time base
	uint32_t flags = kFrameOk;
};

// One camera of the rig. Every backend is a small state machine
// (Closed -> Opened -> Configured -> Streaming -> Recovering) with a guard at
// the top of each public call; it never allocates once streaming.
class Camera
{
public:
	virtual ~Camera() = default;
	virtual const char *name() const = 0;
	virtual CameraState state() const = 0;

	virtual Status configure(const CameraConfig &config) = 0;
	virtual Status start() = 0;
	virtual Status stop() = 0;
	// Waits up to timeoutNs for the next filled buffer. -EAGAIN on timeout,
	// -ENODEV when the device is gone (the backend then recovers by itself and
	// later calls succeed again), -EIO on a driver error.
	virtual Status dequeue(FrameBuffer &out, int64_t timeoutNs) = 0;
	// Gives the buffer back to the backend (requeues it).
	virtual Status release(const FrameBuffer &frame) = 0;
};

} // namespace pirouette::hal
