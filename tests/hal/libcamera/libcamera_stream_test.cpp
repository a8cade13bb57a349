// SPDX-License-Identifier: Apache-2.0
// Streams from the first libcamera camera; skipped (exit 77) without one.
#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/hal/clock.h"
#include "pirouette/libcam/camera.h"

namespace {

pirouette::libcam::Manager *gManager = nullptr;

TEST(LibcameraStream, StreamsThirtyFrames)
{
	using namespace pirouette;
	hal::MonotonicClock clock;
	libcam::LibcameraCamera cam(*gManager, clock, libcam::LibcameraOptions{});
	hal::CameraConfig c;
	c.width = 640;
	c.height = 480;
	c.format = hal::PixelFormat::Yuyv;
	c.trigger = hal::TriggerMode::FreeRun;
	ASSERT_TRUE(cam.configure(c));
	ASSERT_TRUE(cam.start());
	int64_t last = 0;
	for (int i = 0; i < 30; ++i) {
		hal::FrameBuffer f;
		ASSERT_TRUE(cam.dequeue(f, 2'000'000'000)) << i;
		EXPECT_GT(f.exposureMidNs, last);
		last = f.exposureMidNs;
		ASSERT_TRUE(cam.release(f));
	}
	ASSERT_TRUE(cam.stop());
}

} // namespace

int main(int argc, char **argv)
{
	pirouette::libcam::Manager manager;
	pirouette::Status s = manager.start();
	if (!s) {
		std::printf("SKIP: libcamera camera manager does not start here: %s\n", s.message());
		return 77;
	}
	if (manager.cameraCount() == 0) {
		std::printf("SKIP: no libcamera camera on this host (needs a real sensor or UVC camera)\n");
		return 77;
	}
	gManager = &manager;
	::testing::InitGoogleTest(&argc, argv);
	return RUN_ALL_TESTS();
}
