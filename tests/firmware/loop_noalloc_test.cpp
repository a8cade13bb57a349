// SPDX-License-Identifier: Apache-2.0
// The whole box loop allocates nothing after warm-up: FrameLoop + the real
// TrackingPipeline (evidence + tracker of model::exampleModel(), 50
// particles) + every sink (candump log, OSC and VMC over a fake UDP socket,
// SocketCAN on a fake CAN socket), frames from two fake V4L2 devices in YUYV
// converted by YuyvToRgbCamera (320x240, the smallest size the V4L2 backend
// takes; the evidence stage needs two cameras), the GPIO trigger on
// a fake line, for 10,000 frame sets with the allocation tripwire armed
// (common/testing). Then the same for LoopRunner's three threads on the fake
// real-time rig.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/common/rig.h"
#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/gpiod/trigger.h"
#include "pirouette/model/model.h"
#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"
#include "pirouette/v4l2/camera.h"

#include "../hal/counting_io.h"
#include "../hal/gpiod/quiet_line.h"
#include "../hal/v4l2/fake_v4l2_device.h"
#include "../hal/v4l2/manual_clock.h"
#include "fake_rig.h"
#include "loop.h"
#include "loop_pipeline.h"
#include "roots/rgb_camera.h"
#include "roots/trackers.h"

using namespace pirouette;
using namespace pirouette::firmware;
namespace tripwire = common::tripwire;

namespace {

constexpr int kW = 320, kH = 240; // the smallest size the V4L2 backend takes

using hal::test::CountingCanIo;
using hal::test::CountingUdpIo;

common::Rig twoCameraRig()
{
	common::Rig rig;
	rig.frameRateHz = 30.0;
	rig.cameras.push_back(common::lookAtCamera("c0", { 3800, 2000, 0 }, { 0, 950, 0 }, kW, kH, 62));
	rig.cameras.push_back(common::lookAtCamera("c1", { -3800, 2000, 0 }, { 0, 950, 0 }, kW, kH, 62));
	return rig;
}

} // namespace

TEST(WholeLoop, TenThousandFrameSetsWithoutAnAllocation)
{
	hal::test::ManualClock clock;
	const common::Rig rig = twoCameraRig();

	// Cameras: fake V4L2 devices offering YUYV at the rig's size, converted.
	v4l2::test::FakeV4l2Device dev0, dev1;
	dev1.paths = { "/dev/video1" };
	for (auto *d : { &dev0, &dev1 })
		d->formats = { V4L2_PIX_FMT_YUYV };
	v4l2::V4l2Options o0, o1;
	std::strcpy(o1.device, "/dev/video1");
	o1.cameraIndex = 1;
	v4l2::V4l2Camera v0(dev0, clock, o0), v1(dev1, clock, o1);
	ASSERT_TRUE(v0.open());
	ASSERT_TRUE(v1.open());
	YuyvToRgbCamera c0(v0), c1(v1);
	hal::CameraConfig cc;
	cc.width = kW;
	cc.height = kH;
	cc.format = hal::PixelFormat::Rgb24;
	cc.trigger = hal::TriggerMode::FreeRun;
	for (YuyvToRgbCamera *c : { &c0, &c1 }) {
		ASSERT_TRUE(c->configure(cc));
		ASSERT_TRUE(c->start());
	}
	hal::Camera *cams[2] = { &c0, &c1 };

	gpiod::test::QuietLine line;
	gpiod::GpioTrigger trigger(line, clock, gpiod::GpioTriggerOptions{});
	ASSERT_TRUE(trigger.configure(hal::TriggerConfig{}));
	ASSERT_TRUE(trigger.start());

	// The tracker of the example model, as runFirmware builds it.
	const std::string modelPath = testing::TempDir() + "/noalloc_" + std::to_string(::getpid()) + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) << why.message();
	TrackerBundle bundle;
	TrackerOptions to;
	to.particles = 50;
	std::string err;
	ASSERT_TRUE(bundle.build(modelPath, 30.f, to, &err)) << err;
	::unlink(modelPath.c_str());
	TrackingPipeline pipeline;
	ASSERT_TRUE(pipeline.init(rig, bundle.body, bundle.blobShapes(), *bundle.tracker, clock));

	// Every sink.
	socketcan::CandumpSink candump(clock);
	const int devnull = ::open("/dev/null", O_WRONLY);
	ASSERT_GE(devnull, 0);
	candump.attach(devnull);
	CountingCanIo canIo;
	socketcan::SocketCanSink can(canIo, clock, socketcan::CanSinkOptions{});
	ASSERT_TRUE(can.open());
	CountingUdpIo udpIo;
	udp::OscSink osc(udpIo, clock, udp::OscSinkOptions{});
	ASSERT_TRUE(osc.open());
	udp::OscSinkOptions vo;
	vo.schema = udp::OscSinkOptions::Schema::Vmc;
	udp::OscSink vmc(udpIo, clock, vo);
	ASSERT_TRUE(vmc.open());
	hal::PoseSink *sinks[4] = { &candump, &can, &osc, &vmc };

	FrameLoop loop;
	LoopConfig lc;
	lc.frameSet.matchByTime = false; // the fake devices keep their own time base
	lc.samples = 256;                // the rings wrap during the run
	ASSERT_TRUE(loop.init(trigger, cams, 2, clock, clock, pipeline, sinks, 4, lc));

	// The tripwire itself works (volatile: the pair must not be elided).
	tripwire::reset();
	tripwire::arm();
	int *volatile probe = new int(1);
	delete probe;
	tripwire::disarm();
	ASSERT_EQ(tripwire::allocations(), 1u);
	tripwire::reset();

	const int kWarmUp = 40;
#if defined(__SANITIZE_ADDRESS__) || defined(__aarch64__) || defined(__arm__)
	// Sanitizer builds are ~10x slower and count operator new only (no malloc
	// hook), and the ARM builds run under qemu (10,000 sets took 1163 s there
	// on the loaded machine): a shorter run; the 10,000-set proof is the host
	// Release run.
	const int kSets = 2'000;
#else
	const int kSets = 10'000;
#endif
	for (int i = 0; i < kWarmUp + kSets; ++i) {
		if (i == kWarmUp)
			tripwire::arm();
		const Status s = loop.runOnce();
		if (!s) {
			tripwire::disarm();
			FAIL() << "frame " << i << ": " << s.message();
		}
	}
	tripwire::disarm();
	::close(devnull);
	EXPECT_EQ(tripwire::allocations(), 0u)
		<< "allocation in the loop, last " << tripwire::lastAllocationBytes() << " bytes";
	const LoopCounters &c = loop.counters();
	EXPECT_EQ(c.frames, uint64_t(kWarmUp + kSets));
	EXPECT_EQ(c.partialSets, 0u);
	EXPECT_EQ(c.sinkErrors, 0u);
	EXPECT_EQ(c0.convertedFrames(), uint64_t(kWarmUp + kSets));
	EXPECT_EQ(canIo.frames, uint64_t(kWarmUp + kSets) * socketcan::kFramesPerPose);
	EXPECT_EQ(udpIo.datagrams, 2u * uint64_t(kWarmUp + kSets));
	const PipelineCounters &pc = pipeline.counters();
	// The tracker ran (searched, re-initialised), not only the background learner.
	EXPECT_GT(pc.trackedFrames + pc.reinitialisations, uint64_t(kSets) / 4);
	std::printf("%d frame sets: tracked %llu, lost %llu, re-initialisations %llu, no data %llu; "
		    "%llu allocations while armed (malloc hooked: %s)\n",
		    kSets, (unsigned long long)pc.trackedFrames, (unsigned long long)pc.lostFrames,
		    (unsigned long long)pc.reinitialisations, (unsigned long long)pc.noDataFrames,
		    (unsigned long long)tripwire::allocations(), tripwire::mallocHooked() ? "yes" : "no");
}

// LoopRunner's threads (queue hand-overs, edge queue, condition variables)
// on the fake real-time rig: nothing allocates once they run.
TEST(WholeLoop, LoopRunnerThreadsDoNotAllocate)
{
	test::PulseBoard board;
	test::PulseLine pl(board);
	hal::MonotonicClock clock;
	gpiod::GpioTrigger trig(pl, clock, gpiod::GpioTriggerOptions{});
	ASSERT_TRUE(trig.configure(hal::TriggerConfig{}));
	test::PulsedCamera a(board, 0, 0), b(board, 1, 1'000'000);
	hal::Camera *cams[2] = { &a, &b };
	test::TimedProcessor proc;
	proc.costNs = 40'000'000; // slower than the period: the drop path runs too
	CountingUdpIo udpIo;
	udp::OscSink osc(udpIo, clock, udp::OscSinkOptions{});
	ASSERT_TRUE(osc.open());
	hal::PoseSink *sinks[1] = { &osc };
	LoopRunner runner;
	FrameLoop loop;
	ASSERT_TRUE(loop.init(runner.edgeSource(), cams, 2, clock, clock, proc, sinks, 1));
	ASSERT_TRUE(trig.start());
	ASSERT_TRUE(runner.start(loop, trig));
	common::sleepUntilMonotonicNs(common::monotonicNs() + 300'000'000);
	tripwire::reset();
	tripwire::arm();
	common::sleepUntilMonotonicNs(common::monotonicNs() + 1'000'000'000);
	tripwire::disarm();
	runner.stop();
	EXPECT_EQ(tripwire::allocations(), 0u) << "last " << tripwire::lastAllocationBytes() << " bytes";
	EXPECT_GT(loop.counters().droppedSets, 0u);
	EXPECT_GT(loop.counters().frames, 20u);
}
