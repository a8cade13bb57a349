// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/v4l2/io.h"

namespace pirouette::v4l2 {

// Compile-time maxima: the buffer table is a fixed array, never grown.
inline constexpr uint32_t kMaxBuffers = 8;
inline constexpr uint32_t kMinWidth = 320, kMinHeight = 240;
inline constexpr uint32_t kMaxWidth = 1280, kMaxHeight = 720;
inline constexpr size_t kMaxPath = 128;
inline constexpr size_t kMaxControlName = 32;

struct V4l2Options {
	// "/dev/video0", any absolute path (e.g. /dev/v4l/by-path/...), or a bare
	// /dev/v4l/by-id/ name such as "usb-Arducam_OV9281_USB_Camera-video-index0"
	// (stable across reboots and USB re-enumeration, which is what a rig wants).
	char device[kMaxPath] = "/dev/video0";
	uint32_t cameraIndex = 0; // index in the rig, copied into every FrameBuffer
	// External trigger: V4L2 has no standard control for it, so the control is
	// named here (matched against VIDIOC_QUERYCTRL names, case-insensitive, and
	// v4l2-ctl's spelling works too: "trigger_mode" == "Trigger Mode") with
	// the values that switch it on (TriggerMode::External) and off (FreeRun).
	// Empty name: the camera has no trigger control (External then fails).
	char triggerControl[kMaxControlName] = "";
	int32_t triggerOnValue = 1;
	int32_t triggerOffValue = 0;
	// Mid-exposure estimate (see docs/hardware.md). 0 = read
	// V4L2_CID_EXPOSURE_ABSOLUTE (100 us units) from the driver if it has it.
	uint32_t exposureUs = 0;
	// Time from end of exposure to the driver's end-of-frame timestamp
	// (sensor readout + transfer); only used when the driver stamps at EOF.
	uint32_t readoutUs = 0;
	// Recovery: how often to try reopening a vanished device, and how many
	// consecutive EIO from DQBUF make us restart the stream.
	int64_t reopenIntervalNs = 500'000'000;
	uint32_t maxConsecutiveEio = 3;
};

struct V4l2Stats {
	uint64_t frames = 0;
	uint64_t droppedFrames = 0; // from sequence gaps
	uint64_t corruptFrames = 0; // V4L2_BUF_FLAG_ERROR
	uint64_t timeouts = 0;
	uint64_t eio = 0;
	uint64_t deviceLost = 0; // ENODEV seen
	uint64_t recoveries = 0; // successful reopen + restart
	uint64_t failedReopens = 0;
};

// A V4L2 capture device with mmap streaming. Lifecycle:
//   Closed -open()-> Opened -configure()-> Configured -start()-> Streaming
//   Streaming -(ENODEV / repeated EIO)-> Recovering -(reopen ok)-> Streaming
// Every public call checks the state first. After start() nothing allocates:
// buffers are a fixed table of mmap'ed driver buffers, lent zero-copy.
class V4l2Camera final : public hal::Camera
{
public:
	V4l2Camera(V4l2Io &io, hal::Clock &clock, const V4l2Options &options);
	~V4l2Camera() override;
	V4l2Camera(const V4l2Camera &) = delete;
	V4l2Camera &operator=(const V4l2Camera &) = delete;

	const char *name() const override { return path_; }
	hal::CameraState state() const override { return state_; }

	Status open();
	void close();
	// The pixel formats (fourccs) the device offers (VIDIOC_ENUM_FMT), in the
	// driver's order; needs an open device. Returns how many were written (at
	// most `max`), or a negative errno.
	int offeredFormats(uint32_t *fourccs, int max);
	Status configure(const hal::CameraConfig &config) override;
	Status start() override;
	Status stop() override;
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;
	Status release(const hal::FrameBuffer &frame) override;

	const V4l2Stats &stats() const { return stats_; }
	// What the driver actually accepted (valid once Configured).
	uint32_t bytesPerLine() const { return bytesPerLine_; }
	uint32_t sizeImage() const { return sizeImage_; }
	uint32_t bufferCount() const { return nBuffers_; }
	uint32_t intervalNum() const { return intervalNum_; }
	uint32_t intervalDen() const { return intervalDen_; }
	int64_t exposureNs() const { return exposureNs_; }

private:
	struct Buffer {
		void *data = nullptr;
		size_t length = 0;
		bool lent = false;
	};

	Status openDevice();
	Status setupAll(); // format, interval, trigger, buffers, in that order
	Status setupFormat();
	Status setupInterval();
	Status setupTrigger();
	Status setupBuffers();
	void freeBuffers();
	Status streamOn();
	void streamOff();
	void teardown();
	Status enterRecovering(int err, const char *why);
	Status tryRecover();
	int findControl(const char *wanted, uint32_t &id);

	V4l2Io &io_;
	hal::Clock &clock_;
	V4l2Options options_;
	char path_[kMaxPath + 16] = {};

	hal::CameraState state_ = hal::CameraState::Closed;
	hal::CameraConfig config_{};
	bool configured_ = false; // config_ is valid (needed to recover)
	int fd_ = -1;
	uint32_t caps_ = 0;
	uint32_t pixFmt_ = 0;
	uint32_t bytesPerLine_ = 0;
	uint32_t sizeImage_ = 0;
	uint32_t intervalNum_ = 0, intervalDen_ = 0;
	int64_t exposureNs_ = 0;

	std::array<Buffer, kMaxBuffers> buffers_{};
	uint32_t nBuffers_ = 0;
	uint32_t lent_ = 0;
	// Bumped on every teardown so a release() of a buffer lent before a
	// recovery is recognised and ignored.
	uint32_t generation_ = 0;

	bool haveSeq_ = false;
	uint32_t lastSeq_ = 0;
	uint64_t seqBase_ = 0; // 64-bit extension of the driver's 32-bit counter
	uint64_t lastSeq64_ = 0;
	bool gapPending_ = false; // first frame after a restart
	uint32_t consecutiveEio_ = 0;
	int64_t nextReopenNs_ = 0;

	V4l2Stats stats_{};
};

// The V4L2 fourccs callers choose between (linux/videodev2.h values, here so
// a composition root need not include the kernel header).
constexpr uint32_t fourcc(char a, char b, char c, char d)
{
	return uint32_t(uint8_t(a)) | uint32_t(uint8_t(b)) << 8 | uint32_t(uint8_t(c)) << 16 |
	       uint32_t(uint8_t(d)) << 24;
}
inline constexpr uint32_t kFourccRgb24 = fourcc('R', 'G', 'B', '3');
inline constexpr uint32_t kFourccBgr24 = fourcc('B', 'G', 'R', '3');
inline constexpr uint32_t kFourccYuyv = fourcc('Y', 'U', 'Y', 'V');

// A fourcc as its four characters ("YUYV", "MJPG"), for messages.
struct FourccName {
	char text[5];
};
FourccName fourccName(uint32_t fourcc);

// BT.601 limited-range YUYV (4:2:2) to packed RGB24, for the evidence stage or
// a debug dump. Integer arithmetic, no allocation: `rgb` holds width*height*3.
void yuyvToRgb(const uint8_t *yuyv, uint32_t width, uint32_t height, uint32_t stride, uint8_t *rgb);

} // namespace pirouette::v4l2
