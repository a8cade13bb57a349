// SPDX-License-Identifier: Apache-2.0
// Linux board composition root (the box): V4L2 cameras (one device per rig
// camera, matched by name in the firmware config), a GPIO trigger (libgpiod),
// CLOCK_MONOTONIC. Pixel format: RGB24 or BGR24 when the device offers one
// (lent zero-copy), else YUYV converted to RGB24 (YuyvToRgbCamera); a device
// with none of these is refused with the formats it offers. Outputs are built
// by runFirmware() from the config. Box-side code: links only hal_v4l2 /
// hal_gpiod (libgpiod) and the loop. A camera or GPIO chip that is not there
// does not stop the box: it starts without it (the status says so) and the
// device is connected when it appears (roots/device_retry.h).
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>

#include "pirouette/common/log.h"
#include "pirouette/gpiod/gpio_line.h"
#include "pirouette/gpiod/trigger.h"
#include "pirouette/v4l2/camera.h"
#include "pirouette/v4l2/io.h"

#include "roots/board.h"
#include "roots/device_retry.h"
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

// One rig camera on its V4L2 device: (re)connects it -- open, choose the
// pixel format, configure, start -- on the board's build() and then on the
// device retrier's thread (RetryingCamera). The RGB conversion is allocated
// on the first connection that needs it, never on the frame path.
class LinuxCamera final : public CameraConnector
{
public:
	LinuxCamera(v4l2::V4l2Io &io, hal::Clock &clock, const v4l2::V4l2Options &vo, std::string rigName,
		    std::string device, hal::CameraConfig cc)
		: v4l2_(io, clock, vo), rigName_(std::move(rigName)), device_(std::move(device)), cc_(cc)
	{
	}
	Status connect(std::string *why) override
	{
		const std::string what = "camera " + rigName_ + " (" + device_ + ")";
		if (Status s = v4l2_.open(); !s) {
			*why = what + ": cannot open: " + s.message();
			return s;
		}
		uint32_t offered[kMaxFormats];
		const int nOffered = v4l2_.offeredFormats(offered, kMaxFormats);
		if (nOffered < 0) {
			*why = what + ": cannot list its pixel formats (VIDIOC_ENUM_FMT): " + strerror(-nOffered);
			v4l2_.close();
			return Status::error(nOffered, "VIDIOC_ENUM_FMT failed");
		}
		FormatChoice fc;
		if (!chooseFormat(offered, nOffered, fc)) {
			std::string list;
			for (int i = 0; i < nOffered; ++i)
				list += std::string(i ? ", " : "") + v4l2::fourccName(offered[i]).text;
			*why = what + ": offers " + (nOffered ? list : std::string("no pixel formats")) +
			       "; the evidence stage needs RGB3 (RGB24), BGR3 (BGR24) or YUYV (converted to RGB24)";
			v4l2_.close();
			return Status::error(-EINVAL, "no usable pixel format");
		}
		convert_ = fc.convert;
		if (convert_ && !rgb_)
			rgb_ = std::make_unique<YuyvToRgbCamera>(v4l2_);
		hal::CameraConfig cc = cc_;
		cc.format = fc.convert ? hal::PixelFormat::Rgb24 : fc.format;
		const char *fmtName = fc.format == hal::PixelFormat::Yuyv    ? "YUYV"
				      : fc.format == hal::PixelFormat::Bgr24 ? "BGR24"
									     : "RGB24";
		if (Status s = camera().configure(cc); !s) {
			*why = what + ": configure " + std::to_string(cc.width) + "x" + std::to_string(cc.height) +
			       " " + fmtName + ": " + s.message();
			v4l2_.close();
			return s;
		}
		if (Status s = camera().start(); !s) {
			*why = what + ": start streaming: " + s.message();
			v4l2_.close();
			return s;
		}
		return Status::ok();
	}
	void disconnect() override
	{
		(void)v4l2_.stop(); // Recovering or Streaming -> closed / configured
		v4l2_.close();
	}
	hal::Camera &camera() override { return convert_ ? static_cast<hal::Camera &>(*rgb_) : v4l2_; }
	bool converts() const { return convert_; }

private:
	static constexpr int kMaxFormats = 32; // a driver lists far fewer
	v4l2::V4l2Camera v4l2_;
	std::unique_ptr<YuyvToRgbCamera> rgb_;
	std::string rigName_, device_;
	hal::CameraConfig cc_;
	bool convert_ = false;
};

class LinuxBoard final : public BoardRoot
{
public:
	LinuxBoard() : v4l2_(&systemV4l2_), line_(&systemLine_) {}
	LinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio, int64_t gpioReopenNs = 1'000'000'000)
		: v4l2_(&v4l2), line_(&gpio), gpioReopenNs_(gpioReopenNs)
	{
	}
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
		// Trigger first: without it no camera gets an exposure. A chip
		// that is not there is re-requested by the trigger itself (on the
		// trigger thread, every reopen interval); a config the trigger
		// refuses ends the build.
		gpiod::GpioTriggerOptions go;
		copyTo(go.chip, cfg.trigger.gpioChip);
		go.line = cfg.trigger.gpioLine;
		go.reopenIntervalNs = gpioReopenNs_;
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
		bool triggerMissing = false;
		if (Status s = trigger_->configure(tc); !s) {
			if (!trigger_->startWithoutLine()) {
				*error = gpio + ": " + s.message();
				return s;
			}
			triggerMissing = true;
			PLOG(Trigger, Warn,
			     "%s: %s; the box starts without it (state no_trigger) and requests it every %.1f s",
			     gpio.c_str(), s.message(), double(gpioReopenNs_) * 1e-9);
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
			hal::CameraConfig cc;
			cc.width = uint32_t(cal.imageWidth);
			cc.height = uint32_t(cal.imageHeight);
			// Waiting + processing + being assembled sets, one in the driver.
			cc.bufferCount = uint32_t(io.loop.queueDepth + 3);
			cc.fpsNum = cfg.trigger.rateNum;
			cc.fpsDen = cfg.trigger.rateDen;
			cc.trigger =
				dev->triggerControl.empty() ? hal::TriggerMode::FreeRun : hal::TriggerMode::External;
			cams_[size_t(c)] = std::make_unique<LinuxCamera>(*v4l2_, clock_, vo, cal.name, dev->device, cc);
			retrying_[size_t(c)] = std::make_unique<RetryingCamera>(*cams_[size_t(c)], cal.name);
			std::string why;
			if (Status s = retrying_[size_t(c)]->connectFirst(&why); !s) {
				// Not the end of the run: the box tracks with the cameras it
				// has; the retrier connects this one when it appears.
				PLOG(Camera, Warn, "%s; the box starts without it and reconnects it in the background",
				     why.c_str());
				io.cameraNames[size_t(c)] = cal.name + "=" + dev->device + " (missing: " + why + ")";
			} else
				io.cameraNames[size_t(c)] = cal.name + "=" + dev->device +
							    (cams_[size_t(c)]->converts() ? " (YUYV->RGB)" : "");
			io.cameras[size_t(c)] = retrying_[size_t(c)].get();
			io.retrying[size_t(c)] = retrying_[size_t(c)].get();
		}
		if (!triggerMissing) {
			if (Status s = trigger_->start(); !s) {
				*error = gpio + ": start: " + s.message();
				return s;
			}
		}
		io.cameraCount = n;
		io.trigger = trigger_.get();
		io.clock = &clock_;
		io.perfClock = &clock_;
		io.threaded = true; // the trigger and the cameras share no state: LoopRunner
		io.retryDevices = true;
		gpiod::GpioTrigger *t = trigger_.get();
		io.triggerState = [t] {
			return t->state() == gpiod::GpioTrigger::State::Recovering ? hal::DeviceState::Reconnecting
										   : hal::DeviceState::Ok;
		};
		return Status::ok();
	}

private:
	hal::MonotonicClock clock_;
	v4l2::SystemV4l2Io systemV4l2_;
	gpiod::GpiodV1Line systemLine_;
	v4l2::V4l2Io *v4l2_;
	gpiod::GpioLine *line_;
	int64_t gpioReopenNs_ = 1'000'000'000;
	std::unique_ptr<gpiod::GpioTrigger> trigger_;
	std::array<std::unique_ptr<LinuxCamera>, kMaxCameras> cams_{};
	std::array<std::unique_ptr<RetryingCamera>, kMaxCameras> retrying_{};
};

} // namespace

std::unique_ptr<BoardRoot> makeLinuxBoard() { return std::make_unique<LinuxBoard>(); }

std::unique_ptr<BoardRoot> makeLinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio)
{
	return std::make_unique<LinuxBoard>(v4l2, gpio);
}

std::unique_ptr<BoardRoot> makeLinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio, int64_t gpioReopenNs)
{
	return std::make_unique<LinuxBoard>(v4l2, gpio, gpioReopenNs);
}

} // namespace pirouette::firmware
