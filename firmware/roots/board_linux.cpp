// SPDX-License-Identifier: Apache-2.0
// Linux board composition root (the box): V4L2 cameras (one device per rig
// camera, matched by name in the firmware config), a GPIO trigger (libgpiod),
// CLOCK_MONOTONIC. Pixel format: RGB24 or BGR24 when the device offers one
// (lent zero-copy), else YUYV converted to RGB24 (YuyvToRgbCamera); a device
// with none of these is refused with the formats it offers. Outputs are built
// by runFirmware() from the config. Box-side code: links only hal_v4l2 /
// hal_gpiod (libgpiod) and the loop. A device that cannot be opened is an
// error naming it -- the run never starts half a rig.
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>

#include "pirouette/gpiod/gpio_line.h"
#include "pirouette/gpiod/trigger.h"
#include "pirouette/v4l2/camera.h"
#include "pirouette/v4l2/io.h"

#include "roots/board.h"
#include "roots/rgb_camera.h"

namespace pirouette::firmware {

namespace {

template<size_t N>
void copyTo(char (&dst)[N], const std::string &s)
{
	snprintf(dst, N, "%s", s.c_str());
}

// What the camera is asked for, in order of preference: 3-channel colour the
// evidence stage takes as it comes, then YUYV (nearly every UVC camera), converted.
struct FormatChoice {
	hal::PixelFormat format = hal::PixelFormat::Rgb24; // asked from the device
	bool convert = false;                              // YUYV -> RGB24 in front of the loop
};

bool chooseFormat(const uint32_t *offered, int n, FormatChoice &out)
{
	const struct {
		uint32_t fourcc;
		FormatChoice choice;
	} kPreference[] = {
		{ v4l2::kFourccRgb24, { hal::PixelFormat::Rgb24, false } },
		{ v4l2::kFourccBgr24, { hal::PixelFormat::Bgr24, false } },
		{ v4l2::kFourccYuyv, { hal::PixelFormat::Yuyv, true } },
	};
	for (const auto &p : kPreference)
		for (int i = 0; i < n; ++i)
			if (offered[i] == p.fourcc) {
				out = p.choice;
				return true;
			}
	return false;
}

class LinuxBoard final : public BoardRoot
{
public:
	LinuxBoard() : v4l2_(&systemV4l2_), line_(&systemLine_) {}
	LinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio) : v4l2_(&v4l2), line_(&gpio) {}
	const char *name() const override { return "linux"; }
	Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &, BoardIo &io,
		     std::string *error) override
	{
		const int n = rig.cameraCount();
		if (n > kMaxCameras) {
			*error = "linux board: the rig has " + std::to_string(n) + " cameras, at most " +
				 std::to_string(kMaxCameras) + " supported";
			return Status::error(-EINVAL, "too many cameras");
		}
		// Trigger first: without it no camera gets an exposure.
		gpiod::GpioTriggerOptions go;
		copyTo(go.chip, cfg.trigger.gpioChip);
		go.line = cfg.trigger.gpioLine;
		trigger_ = std::make_unique<gpiod::GpioTrigger>(*line_, clock_, go);
		hal::TriggerConfig tc;
		tc.mode = cfg.trigger.mode == TriggerSettings::Mode::Output ? hal::TriggerConfig::Mode::Output
									    : hal::TriggerConfig::Mode::External;
		tc.rateNum = cfg.trigger.rateNum;
		tc.rateDen = cfg.trigger.rateDen;
		tc.pulseWidthUs = cfg.trigger.pulseWidthUs;
		tc.activeHigh = cfg.trigger.activeHigh;
		const std::string gpio =
			"GPIO trigger " + cfg.trigger.gpioChip + " line " + std::to_string(cfg.trigger.gpioLine);
		if (Status s = trigger_->configure(tc); !s) {
			*error = gpio + ": " + s.message();
			return s;
		}
		for (int c = 0; c < n; ++c) {
			const common::CameraCalibration &cal = rig.cameras[size_t(c)];
			const CameraDevice *dev = nullptr;
			for (const CameraDevice &d : cfg.cameras)
				if (d.name == cal.name)
					dev = &d;
			if (!dev) {
				*error = "linux board: rig camera '" + cal.name +
					 "' has no device in the firmware config (cameras: - { name: " + cal.name +
					 ", device: /dev/videoN })";
				return Status::error(-EINVAL, "camera without device");
			}
			v4l2::V4l2Options vo;
			copyTo(vo.device, dev->device);
			vo.cameraIndex = uint32_t(c);
			copyTo(vo.triggerControl, dev->triggerControl);
			vo.triggerOnValue = dev->triggerOn;
			vo.triggerOffValue = dev->triggerOff;
			vo.exposureUs = dev->exposureUs;
			cams_[size_t(c)] = std::make_unique<v4l2::V4l2Camera>(*v4l2_, clock_, vo);
			const std::string what = "camera " + cal.name + " (" + dev->device + ")";
			if (Status s = cams_[size_t(c)]->open(); !s) {
				*error = what + ": cannot open: " + s.message();
				return s;
			}
			uint32_t offered[kMaxFormats];
			const int nOffered = cams_[size_t(c)]->offeredFormats(offered, kMaxFormats);
			if (nOffered < 0) {
				*error = what +
					 ": cannot list its pixel formats (VIDIOC_ENUM_FMT): " + strerror(-nOffered);
				return Status::error(nOffered, "VIDIOC_ENUM_FMT failed");
			}
			FormatChoice fc;
			if (!chooseFormat(offered, nOffered, fc)) {
				std::string list;
				for (int i = 0; i < nOffered; ++i)
					list += std::string(i ? ", " : "") + v4l2::fourccName(offered[i]).text;
				*error =
					what + ": offers " + (nOffered ? list : std::string("no pixel formats")) +
					"; the evidence stage needs RGB3 (RGB24), BGR3 (BGR24) or YUYV (converted to RGB24)";
				return Status::error(-EINVAL, "no usable pixel format");
			}
			hal::Camera *cam = cams_[size_t(c)].get();
			if (fc.convert) {
				rgb_[size_t(c)] = std::make_unique<YuyvToRgbCamera>(*cams_[size_t(c)]);
				cam = rgb_[size_t(c)].get();
			}
			hal::CameraConfig cc;
			cc.width = uint32_t(cal.imageWidth);
			cc.height = uint32_t(cal.imageHeight);
			cc.format = fc.convert ? hal::PixelFormat::Rgb24 : fc.format;
			// Waiting + processing + being assembled sets, one in the driver.
			cc.bufferCount = uint32_t(io.loop.queueDepth + 3);
			cc.fpsNum = cfg.trigger.rateNum;
			cc.fpsDen = cfg.trigger.rateDen;
			cc.trigger =
				dev->triggerControl.empty() ? hal::TriggerMode::FreeRun : hal::TriggerMode::External;
			const char *fmtName = fc.format == hal::PixelFormat::Yuyv    ? "YUYV"
					      : fc.format == hal::PixelFormat::Bgr24 ? "BGR24"
										     : "RGB24";
			if (Status s = cam->configure(cc); !s) {
				*error = what + ": configure " + std::to_string(cc.width) + "x" +
					 std::to_string(cc.height) + " " + fmtName + ": " + s.message();
				return s;
			}
			if (Status s = cam->start(); !s) {
				*error = what + ": start streaming: " + s.message();
				return s;
			}
			io.cameras[size_t(c)] = cam;
			io.cameraNames[size_t(c)] = cal.name + "=" + dev->device + (fc.convert ? " (YUYV->RGB)" : "");
		}
		if (Status s = trigger_->start(); !s) {
			*error = gpio + ": start: " + s.message();
			return s;
		}
		io.cameraCount = n;
		io.trigger = trigger_.get();
		io.clock = &clock_;
		io.perfClock = &clock_;
		io.threaded = true; // the trigger and the cameras share no state: LoopRunner
		return Status::ok();
	}

private:
	static constexpr int kMaxFormats = 32; // a driver lists far fewer
	hal::MonotonicClock clock_;
	v4l2::SystemV4l2Io systemV4l2_;
	gpiod::GpiodV1Line systemLine_;
	v4l2::V4l2Io *v4l2_;
	gpiod::GpioLine *line_;
	std::unique_ptr<gpiod::GpioTrigger> trigger_;
	std::array<std::unique_ptr<v4l2::V4l2Camera>, kMaxCameras> cams_{};
	std::array<std::unique_ptr<YuyvToRgbCamera>, kMaxCameras> rgb_{};
};

} // namespace

std::unique_ptr<BoardRoot> makeLinuxBoard() { return std::make_unique<LinuxBoard>(); }

std::unique_ptr<BoardRoot> makeLinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio)
{
	return std::make_unique<LinuxBoard>(v4l2, gpio);
}

} // namespace pirouette::firmware
