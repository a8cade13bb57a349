// SPDX-License-Identifier: Apache-2.0
#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>

#include <gtest/gtest.h>

#include "pirouette/v4l2/camera.h"

#include "fake_v4l2_device.h"
#include "manual_clock.h"

namespace pirouette::v4l2 {
namespace {

using hal::CameraConfig;
using hal::CameraState;
using hal::FrameBuffer;
using hal::PixelFormat;
using hal::TriggerMode;

constexpr uint32_t kTriggerCid = V4L2_CID_USER_BASE + 0x1090;

class V4l2CameraTest : public ::testing::Test
{
protected:
	V4l2CameraTest()
	{
		std::strcpy(options.triggerControl, "trigger_mode"); // v4l2-ctl spelling
		config.width = 640;
		config.height = 480;
		config.format = PixelFormat::Yuyv;
		config.trigger = TriggerMode::External;
		config.bufferCount = 4;
	}
	void startStreaming(V4l2Camera &cam)
	{
		ASSERT_TRUE(cam.configure(config)) << "configure";
		ASSERT_TRUE(cam.start());
		ASSERT_EQ(cam.state(), CameraState::Streaming);
	}

	test::FakeV4l2Device dev;
	hal::test::ManualClock clock;
	V4l2Options options;
	CameraConfig config;
};

TEST_F(V4l2CameraTest, StreamsFramesWithSequenceAndMidExposureTimestamps)
{
	V4l2Camera cam(dev, clock, options);
	EXPECT_EQ(cam.state(), CameraState::Closed);
	ASSERT_TRUE(cam.open());
	EXPECT_EQ(cam.state(), CameraState::Opened);
	startStreaming(cam);
	EXPECT_EQ(dev.fmtFourcc, V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(dev.fmtWidth, 640u);
	EXPECT_EQ(cam.bufferCount(), 4u);
	EXPECT_EQ(cam.bytesPerLine(), 1280u);
	EXPECT_EQ(dev.controls[kTriggerCid].value, 1) << "external trigger control set";
	EXPECT_EQ(cam.exposureNs(), 5'000'000) << "read from V4L2_CID_EXPOSURE_ABSOLUTE";
	EXPECT_EQ(dev.queued(), 4u);

	for (int i = 0; i < 20; ++i) {
		FrameBuffer f;
		int64_t ts = dev.nextTimestampNs;
		ASSERT_TRUE(cam.dequeue(f, 10'000'000)) << i;
		EXPECT_EQ(f.sequence, static_cast<uint64_t>(i));
		EXPECT_EQ(f.flags, hal::kFrameOk);
		EXPECT_EQ(f.width, 640u);
		EXPECT_EQ(f.stride, 1280u);
		EXPECT_EQ(f.bytes, 640u * 480u * 2u);
		EXPECT_EQ(f.data[0], static_cast<uint8_t>(i));
		// End-of-frame stamp: mid-exposure is half an exposure earlier.
		EXPECT_EQ(f.exposureMidNs, ts - 2'500'000);
		EXPECT_EQ(f.dequeueNs, clock.nowNs());
		ASSERT_TRUE(cam.release(f));
	}
	EXPECT_EQ(cam.stats().frames, 20u);
	EXPECT_EQ(cam.stats().droppedFrames, 0u);
	ASSERT_TRUE(cam.stop());
	EXPECT_EQ(cam.state(), CameraState::Configured);
	EXPECT_FALSE(dev.streaming);
	cam.close();
	EXPECT_EQ(dev.openFds, 0);
	EXPECT_EQ(dev.mapped, 0);
}

TEST_F(V4l2CameraTest, StartOfExposureStampAndConfiguredReadout)
{
	dev.timestampSoe = true;
	options.exposureUs = 2000;
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	int64_t ts = dev.nextTimestampNs;
	ASSERT_TRUE(cam.dequeue(f, 0));
	EXPECT_EQ(f.exposureMidNs, ts + 1'000'000);
	ASSERT_TRUE(cam.release(f));

	V4l2Camera eof(dev, clock, [&] {
		V4l2Options o = options;
		o.readoutUs = 8000;
		return o;
	}());
	cam.close();
	dev.timestampSoe = false;
	startStreaming(eof);
	ts = dev.nextTimestampNs;
	ASSERT_TRUE(eof.dequeue(f, 0));
	EXPECT_EQ(f.exposureMidNs, ts - 8'000'000 - 1'000'000);
}

TEST_F(V4l2CameraTest, OpensByIdName)
{
	dev.paths = { "/dev/v4l/by-id/usb-Arducam_OV9281-video-index0" };
	std::strcpy(options.device, "usb-Arducam_OV9281-video-index0");
	V4l2Camera cam(dev, clock, options);
	EXPECT_STREQ(cam.name(), "/dev/v4l/by-id/usb-Arducam_OV9281-video-index0");
	EXPECT_TRUE(cam.open());
}

TEST_F(V4l2CameraTest, NegotiatesEachFormatAndSize)
{
	const PixelFormat formats[] = { PixelFormat::Yuyv, PixelFormat::Grey, PixelFormat::Mjpeg };
	const uint32_t fourcc[] = { V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_MJPEG };
	const uint32_t sizes[][2] = { { 320, 240 }, { 640, 480 }, { 1280, 720 } };
	for (int fi = 0; fi < 3; ++fi) {
		for (auto &s : sizes) {
			V4l2Camera cam(dev, clock, options);
			config.format = formats[fi];
			config.width = s[0];
			config.height = s[1];
			ASSERT_TRUE(cam.configure(config)) << fi << " " << s[0];
			EXPECT_EQ(dev.fmtFourcc, fourcc[fi]);
			ASSERT_TRUE(cam.start());
			FrameBuffer f;
			ASSERT_TRUE(cam.dequeue(f, 0));
			EXPECT_EQ(f.format, formats[fi]);
			EXPECT_EQ(f.width, s[0]);
			if (formats[fi] == PixelFormat::Mjpeg) {
				EXPECT_EQ(f.stride, 0u);
				EXPECT_LT(f.bytes, static_cast<size_t>(cam.sizeImage())) << "bytesused, not length";
			}
			ASSERT_TRUE(cam.release(f));
		}
	}
}

TEST_F(V4l2CameraTest, ListsOfferedFormats)
{
	V4l2Camera cam(dev, clock, options);
	uint32_t f[8];
	EXPECT_EQ(cam.offeredFormats(f, 8), -EBADF) << "needs an open device";
	ASSERT_TRUE(cam.open());
	ASSERT_EQ(cam.offeredFormats(f, 8), 3);
	EXPECT_EQ(f[0], uint32_t(V4L2_PIX_FMT_YUYV));
	EXPECT_EQ(f[2], uint32_t(V4L2_PIX_FMT_MJPEG));
	EXPECT_EQ(cam.offeredFormats(f, 2), 2) << "bounded by the caller's array";
	EXPECT_STREQ(fourccName(V4L2_PIX_FMT_MJPEG).text, "MJPG");
	EXPECT_STREQ(fourccName(V4L2_PIX_FMT_RGB24).text, "RGB3");
	dev.failNext(VIDIOC_ENUM_FMT, EIO);
	EXPECT_EQ(cam.offeredFormats(f, 8), -EIO);
}

TEST_F(V4l2CameraTest, RejectsWhatTheDeviceDoesNotOffer)
{
	V4l2Camera cam(dev, clock, options);
	config.width = 800; // the fake adjusts to 640x480: must be refused
	config.height = 600;
	Status s = cam.configure(config);
	EXPECT_EQ(s.code(), -EINVAL);
	EXPECT_EQ(cam.state(), CameraState::Opened);

	config.width = 640;
	config.height = 480;
	config.format = PixelFormat::Rgb24; // the fake turns it into YUYV
	EXPECT_EQ(cam.configure(config).code(), -EINVAL);

	config.format = PixelFormat::Yuyv;
	config.width = 1920; // outside the backend's range
	config.height = 1080;
	EXPECT_EQ(cam.configure(config).code(), -EINVAL);
	config.width = 640;
	config.height = 480;
	config.bufferCount = 1;
	EXPECT_EQ(cam.configure(config).code(), -EINVAL);
	config.bufferCount = 4;
	EXPECT_TRUE(cam.configure(config));
}

TEST_F(V4l2CameraTest, FrameIntervalNegotiation)
{
	V4l2Camera cam(dev, clock, options);
	config.fpsNum = 60;
	ASSERT_TRUE(cam.configure(config));
	EXPECT_EQ(dev.intervalDen, 60u);
	EXPECT_EQ(cam.intervalNum(), 1u);
	EXPECT_EQ(cam.intervalDen(), 60u);
	config.fpsNum = 25; // the fake rounds to 30: accepted with a warning
	ASSERT_TRUE(cam.configure(config));
	EXPECT_EQ(cam.intervalDen(), 30u);

	dev.hasTimePerFrame = false; // externally triggered sensors: no interval control
	V4l2Camera cam2(dev, clock, options);
	cam.close();
	EXPECT_TRUE(cam2.configure(config));
}

TEST_F(V4l2CameraTest, TriggerControlFreeRunAndMissing)
{
	dev.controls[kTriggerCid].value = 1;
	config.trigger = TriggerMode::FreeRun;
	{
		V4l2Camera cam(dev, clock, options);
		ASSERT_TRUE(cam.configure(config));
		EXPECT_EQ(dev.controls[kTriggerCid].value, 0);
	}
	config.trigger = TriggerMode::External;
	std::strcpy(options.triggerControl, "Trigger Selector");
	{
		V4l2Camera cam(dev, clock, options);
		EXPECT_EQ(cam.configure(config).code(), -ENOENT);
	}
	options.triggerControl[0] = '\0';
	{
		V4l2Camera cam(dev, clock, options);
		EXPECT_EQ(cam.configure(config).code(), -ENOTSUP);
		config.trigger = TriggerMode::FreeRun;
		EXPECT_TRUE(cam.configure(config)) << "no control needed in free run";
	}
	std::strcpy(options.triggerControl, "  TRIGGER mode ");
	options.triggerOnValue = 7; // out of the control's range
	config.trigger = TriggerMode::External;
	{
		V4l2Camera cam(dev, clock, options);
		EXPECT_EQ(cam.configure(config).code(), -ERANGE);
	}
}

TEST_F(V4l2CameraTest, OpenErrors)
{
	std::strcpy(options.device, "/dev/video9");
	V4l2Camera missing(dev, clock, options);
	EXPECT_EQ(missing.open().code(), -ENOENT);
	EXPECT_EQ(missing.state(), CameraState::Closed);

	std::strcpy(options.device, "/dev/video0");
	dev.hasStreaming = false;
	V4l2Camera noStream(dev, clock, options);
	EXPECT_EQ(noStream.open().code(), -ENOTTY);
	EXPECT_EQ(dev.openFds, 0) << "fd closed on failure";

	dev.hasStreaming = true;
	dev.failNext(VIDIOC_QUERYCAP, ENOTTY);
	V4l2Camera notV4l2(dev, clock, options);
	EXPECT_EQ(notV4l2.open().code(), -ENOTTY);
}

TEST_F(V4l2CameraTest, GuardsRejectCallsInTheWrongState)
{
	V4l2Camera cam(dev, clock, options);
	FrameBuffer f;
	EXPECT_EQ(cam.start().code(), -EBUSY);
	EXPECT_EQ(cam.stop().code(), -EBUSY);
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EBUSY);
	EXPECT_EQ(cam.release(f).code(), -EBUSY);
	ASSERT_TRUE(cam.configure(config));
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EBUSY);
	ASSERT_TRUE(cam.start());
	EXPECT_EQ(cam.configure(config).code(), -EBUSY);
	EXPECT_EQ(cam.open().code(), -EBUSY);
	EXPECT_EQ(cam.start().code(), -EBUSY);
	ASSERT_TRUE(cam.dequeue(f, 0));
	ASSERT_TRUE(cam.release(f));
	EXPECT_EQ(cam.release(f).code(), -EINVAL) << "double release";
}

TEST_F(V4l2CameraTest, TimeoutIsEagain)
{
	dev.autoProduce = false;
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	EXPECT_EQ(cam.dequeue(f, 1'000'000).code(), -EAGAIN);
	// poll says readable but DQBUF finds nothing (a race in the driver).
	dev.produce();
	dev.failNext(VIDIOC_DQBUF, EAGAIN);
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EAGAIN);
	EXPECT_TRUE(cam.dequeue(f, 0));
	EXPECT_EQ(cam.stats().timeouts, 2u);
	EXPECT_EQ(cam.state(), CameraState::Streaming);
}

TEST_F(V4l2CameraTest, SequenceGapsCountDroppedFrames)
{
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	ASSERT_TRUE(cam.dequeue(f, 0));
	ASSERT_TRUE(cam.release(f));
	dev.skipSequence = 3;
	ASSERT_TRUE(cam.dequeue(f, 0));
	EXPECT_EQ(f.sequence, 4u);
	EXPECT_TRUE(f.flags & hal::kFrameGapBefore);
	ASSERT_TRUE(cam.release(f));
	ASSERT_TRUE(cam.dequeue(f, 0));
	EXPECT_EQ(f.flags, hal::kFrameOk);
	EXPECT_EQ(cam.stats().droppedFrames, 3u);
	ASSERT_TRUE(cam.release(f));
	dev.nextBufferError = true;
	ASSERT_TRUE(cam.dequeue(f, 0));
	EXPECT_TRUE(f.flags & hal::kFrameCorrupt);
	EXPECT_EQ(cam.stats().corruptFrames, 1u);
}

TEST_F(V4l2CameraTest, BuffersHeldByTheCallerAreNotRequeued)
{
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer held[4];
	for (auto &f : held)
		ASSERT_TRUE(cam.dequeue(f, 0));
	FrameBuffer extra;
	EXPECT_EQ(cam.dequeue(extra, 0).code(), -EAGAIN) << "all four lent";
	ASSERT_TRUE(cam.release(held[2]));
	ASSERT_TRUE(cam.dequeue(extra, 0));
	EXPECT_EQ(extra.bufferIndex & 0xff, held[2].bufferIndex & 0xff);
}

TEST_F(V4l2CameraTest, UnplugRecoversByItself)
{
	options.reopenIntervalNs = 100'000'000;
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	ASSERT_TRUE(cam.dequeue(f, 0));
	ASSERT_TRUE(cam.release(f));
	ASSERT_TRUE(cam.dequeue(f, 0)); // still held when the cable goes

	dev.unplugged = true;
	FrameBuffer g;
	EXPECT_EQ(cam.dequeue(g, 0).code(), -ENODEV);
	EXPECT_EQ(cam.state(), CameraState::Recovering);
	EXPECT_EQ(cam.stats().deviceLost, 1u);
	EXPECT_EQ(dev.openFds, 0);
	EXPECT_EQ(dev.mapped, 4) << "held buffer keeps the mappings alive";
	EXPECT_EQ(f.data[0], 1) << "the lent frame is still readable";
	EXPECT_EQ(cam.dequeue(g, 0).code(), -ENODEV) << "waits for the lent buffer";
	EXPECT_TRUE(cam.release(f));
	EXPECT_EQ(cam.dequeue(g, 0).code(), -ENODEV) << "device still absent";
	EXPECT_EQ(dev.mapped, 0);
	EXPECT_EQ(cam.stats().failedReopens, 1u);
	EXPECT_EQ(cam.dequeue(g, 0).code(), -ENODEV) << "no retry before the interval";
	EXPECT_EQ(cam.stats().failedReopens, 1u);

	dev.unplugged = false;
	clock.advance(50'000'000);
	EXPECT_EQ(cam.dequeue(g, 0).code(), -ENODEV) << "interval not over yet";
	clock.advance(60'000'000);
	ASSERT_TRUE(cam.dequeue(g, 0));
	EXPECT_EQ(cam.state(), CameraState::Streaming);
	EXPECT_EQ(cam.stats().recoveries, 1u);
	EXPECT_TRUE(g.flags & hal::kFrameGapBefore);
	EXPECT_EQ(g.sequence, 2u) << "sequence keeps counting up";
	EXPECT_EQ(dev.controls[kTriggerCid].value, 1) << "trigger mode restored";
	EXPECT_TRUE(cam.release(f)) << "stale release after recovery is ignored";
	ASSERT_TRUE(cam.release(g));
	ASSERT_TRUE(cam.dequeue(g, 0));
	EXPECT_EQ(g.flags, hal::kFrameOk);
}

TEST_F(V4l2CameraTest, RepeatedEioRestartsTheStream)
{
	options.maxConsecutiveEio = 2;
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	dev.failNext(VIDIOC_DQBUF, EIO, 1);
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EIO);
	EXPECT_EQ(cam.state(), CameraState::Streaming) << "a single EIO is tolerated";
	ASSERT_TRUE(cam.dequeue(f, 0));
	ASSERT_TRUE(cam.release(f));
	dev.failNext(VIDIOC_DQBUF, EIO, 2);
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EIO);
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EIO);
	EXPECT_EQ(cam.state(), CameraState::Recovering);
	int opens = dev.openCount;
	ASSERT_TRUE(cam.dequeue(f, 0)) << "reopened at once";
	EXPECT_EQ(dev.openCount, opens + 1);
	EXPECT_EQ(cam.stats().eio, 3u);
	EXPECT_EQ(cam.stats().recoveries, 1u);
}

TEST_F(V4l2CameraTest, QbufEnodevAndStopWhileRecovering)
{
	V4l2Camera cam(dev, clock, options);
	startStreaming(cam);
	FrameBuffer f;
	ASSERT_TRUE(cam.dequeue(f, 0));
	dev.failNext(VIDIOC_QBUF, ENODEV);
	EXPECT_EQ(cam.release(f).code(), -ENODEV);
	EXPECT_EQ(cam.state(), CameraState::Recovering);
	EXPECT_TRUE(cam.stop());
	EXPECT_EQ(cam.state(), CameraState::Closed);
	EXPECT_EQ(dev.openFds, 0);
	EXPECT_EQ(dev.mapped, 0);
	ASSERT_TRUE(cam.configure(config)) << "reusable after a failed session";
	ASSERT_TRUE(cam.start());
	ASSERT_TRUE(cam.dequeue(f, 0));
}

TEST_F(V4l2CameraTest, StreamonFailureLeavesConfigured)
{
	V4l2Camera cam(dev, clock, options);
	ASSERT_TRUE(cam.configure(config));
	dev.failNext(VIDIOC_STREAMON, EIO);
	EXPECT_EQ(cam.start().code(), -EIO);
	EXPECT_EQ(cam.state(), CameraState::Configured);
	cam.close();
	V4l2Camera cam2(dev, clock, options);
	dev.failNext(VIDIOC_REQBUFS, ENOMEM);
	EXPECT_EQ(cam2.configure(config).code(), -ENOMEM);
	EXPECT_EQ(cam2.state(), CameraState::Opened);
}

TEST(Yuyv, ConvertsGreyAndPrimaries)
{
	// Y=235 U=V=128 -> white; Y=16 -> black; one red-ish pair.
	const uint8_t yuyv[] = { 235, 128, 16, 128, 82, 90, 82, 240 };
	uint8_t rgb[12];
	yuyvToRgb(yuyv, 4, 1, 8, rgb);
	EXPECT_EQ(rgb[0], 255);
	EXPECT_EQ(rgb[1], 255);
	EXPECT_EQ(rgb[2], 255);
	EXPECT_EQ(rgb[3], 0);
	EXPECT_EQ(rgb[5], 0);
	EXPECT_GT(rgb[6], 240); // BT.601 red: Y=82 U=90 V=240
	EXPECT_LT(rgb[7], 10);
	EXPECT_LT(rgb[8], 10);
}

} // namespace
} // namespace pirouette::v4l2
