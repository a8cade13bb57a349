// SPDX-License-Identifier: Apache-2.0
#include <cerrno>
#include <cstring>

#include <gtest/gtest.h>

#include "pirouette/libcam/camera.h"

#include "manual_clock.h"

namespace pirouette::libcam {
namespace {

TEST(LibcameraManager, NotStartedIsAClearError)
{
	Manager mgr;
	hal::test::ManualClock clock;
	LibcameraCamera cam(mgr, clock, LibcameraOptions{});
	hal::CameraConfig c;
	Status s = cam.configure(c);
	EXPECT_EQ(s.code(), -ENODEV);
	EXPECT_STREQ(s.message(), "libcamera: camera manager not started");
	EXPECT_EQ(cam.state(), hal::CameraState::Closed);
	EXPECT_EQ(cam.start().code(), -EBUSY);
	hal::FrameBuffer f;
	EXPECT_EQ(cam.dequeue(f, 0).code(), -EBUSY);
}

TEST(LibcameraManager, StartsAndRejectsAnUnknownCamera)
{
	Manager mgr;
	Status s = mgr.start();
	if (!s)
		GTEST_SKIP() << "CameraManager::start() failed here: " << s.message();
	EXPECT_TRUE(mgr.started());
	std::printf("libcamera cameras on this host: %u\n", mgr.cameraCount());
	char id[kMaxCameraId];
	EXPECT_FALSE(mgr.cameraId(mgr.cameraCount(), id, sizeof(id)));

	hal::test::ManualClock clock;
	LibcameraOptions o;
	std::strcpy(o.cameraId, "/base/no/such/camera@0");
	LibcameraCamera cam(mgr, clock, o);
	EXPECT_STREQ(cam.name(), "libcamera:/base/no/such/camera@0");
	hal::CameraConfig c;
	c.bufferCount = 4;
	s = cam.configure(c);
	EXPECT_EQ(s.code(), -ENODEV);
	EXPECT_STREQ(s.message(), "libcamera: no camera with that id");
	EXPECT_EQ(cam.state(), hal::CameraState::Closed);

	c.bufferCount = 99;
	EXPECT_EQ(cam.configure(c).code(), -EINVAL);

	if (mgr.cameraCount() == 0) {
		LibcameraCamera first(mgr, clock, LibcameraOptions{});
		c.bufferCount = 4;
		s = first.configure(c);
		EXPECT_EQ(s.code(), -ENODEV);
		EXPECT_STREQ(s.message(), "libcamera: no cameras found");
	}
	mgr.stop();
	EXPECT_FALSE(mgr.started());
}

} // namespace
} // namespace pirouette::libcam
