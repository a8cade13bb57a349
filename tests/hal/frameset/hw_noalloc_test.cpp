// SPDX-License-Identifier: Apache-2.0
// After start-up, the hardware path must not allocate: the allocation tripwire
// (counting operator new and, outside ASan, malloc) is armed and thousands of
// frame sets go through two V4L2 cameras (fake devices), the GPIO trigger
// (fake line), the frame-set assembler and the CAN, candump and OSC sinks
// (fake sockets).
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/frameset/assembler.h"
#include "pirouette/gpiod/trigger.h"
#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"
#include "pirouette/v4l2/camera.h"

#include "../counting_io.h"
#include "../gpiod/quiet_line.h"
#include "fake_v4l2_device.h"
#include "manual_clock.h"

namespace pirouette {
namespace {

namespace tripwire = common::tripwire;

using gpiod::test::QuietLine;

using hal::test::CountingCanIo;
using hal::test::CountingUdpIo;

TEST(HardwarePath, NoAllocationOnceStreaming)
{
	hal::test::ManualClock clock;
	v4l2::test::FakeV4l2Device dev0, dev1;
	dev1.paths = { "/dev/video1" };
	v4l2::V4l2Options o0, o1;
	std::strcpy(o1.device, "/dev/video1");
	o1.cameraIndex = 1;
	v4l2::V4l2Camera cam0(dev0, clock, o0), cam1(dev1, clock, o1);
	hal::CameraConfig cc;
	cc.format = hal::PixelFormat::Grey;
	cc.trigger = hal::TriggerMode::FreeRun;
	for (v4l2::V4l2Camera *c : { &cam0, &cam1 }) {
		ASSERT_TRUE(c->configure(cc));
		ASSERT_TRUE(c->start());
	}

	QuietLine line;
	gpiod::GpioTrigger trigger(line, clock, gpiod::GpioTriggerOptions{});
	hal::TriggerConfig tc;
	tc.rateNum = 60;
	ASSERT_TRUE(trigger.configure(tc));
	ASSERT_TRUE(trigger.start());

	frameset::FrameSetAssembler assembler;
	hal::Camera *cams[2] = { &cam0, &cam1 };
	frameset::FrameSetOptions fo;
	fo.matchByTime = false; // the fake devices keep their own time base
	ASSERT_TRUE(assembler.init(trigger, cams, 2, clock, fo));

	CountingCanIo canIo;
	socketcan::SocketCanSink can(canIo, clock, socketcan::CanSinkOptions{});
	ASSERT_TRUE(can.open());
	socketcan::CandumpSink candump(clock);
	int devnull = ::open("/dev/null", O_WRONLY);
	ASSERT_GE(devnull, 0);
	candump.attach(devnull);
	CountingUdpIo udpIo;
	udp::OscSink osc(udpIo, clock, udp::OscSinkOptions{});
	ASSERT_TRUE(osc.open());
	udp::OscSinkOptions vo;
	vo.schema = udp::OscSinkOptions::Schema::Vmc;
	udp::OscSink vmc(udpIo, clock, vo);
	ASSERT_TRUE(vmc.open());

	// The tripwire itself works (volatile: the pair must not be elided).
	tripwire::reset();
	tripwire::arm();
	int *volatile probe = new int(1);
	delete probe;
	tripwire::disarm();
	ASSERT_EQ(tripwire::allocations(), 1u);
	tripwire::reset();

	const int kWarmUp = 10, kSets = 3000;
	uint64_t complete = 0;
	for (int i = 0; i < kWarmUp + kSets; ++i) {
		if (i == kWarmUp)
			tripwire::arm();
		frameset::FrameSet set;
		ASSERT_TRUE(assembler.next(set));
		complete += set.partial ? 0 : 1;
		hal::PoseMessage pose;
		pose.frameSeq = set.triggerSeq;
		pose.exposureMidNs = set.triggerNs;
		pose.camerasUsed = static_cast<uint8_t>(set.presentCount());
		pose.camerasTotal = 2;
		ASSERT_TRUE(can.publish(pose));
		ASSERT_TRUE(candump.publish(pose));
		ASSERT_TRUE(osc.publish(pose));
		ASSERT_TRUE(vmc.publish(pose));
		ASSERT_TRUE(assembler.release(set));
	}
	tripwire::disarm();
	::close(devnull);
	EXPECT_EQ(tripwire::allocations(), 0u)
		<< "allocation on the streaming path, last " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_EQ(complete, static_cast<uint64_t>(kWarmUp + kSets));
	EXPECT_EQ(canIo.frames, static_cast<uint64_t>(kWarmUp + kSets) * socketcan::kFramesPerPose);
	EXPECT_EQ(udpIo.datagrams, 2u * (kWarmUp + kSets));
	std::printf("%d frame sets, %llu CAN frames, %llu datagrams, %llu allocations while armed\n", kSets,
		    static_cast<unsigned long long>(canIo.frames), static_cast<unsigned long long>(udpIo.datagrams),
		    static_cast<unsigned long long>(tripwire::allocations()));
}

} // namespace
} // namespace pirouette
