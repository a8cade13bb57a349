// SPDX-License-Identifier: Apache-2.0
// The fault suite of docs/firmware.md ("Faults"): runFirmware() on the
// simulated rig (sim board, virtual time: every run is the same) with one
// fault each, every pose watched by an observer sink. Per fault: do poses
// keep flowing (one per trigger edge), does the status say why (the 1 Hz
// record's state and device fields, and the pose's own status bits), and how
// long after the fault ends until the box is whole again (rig time, from the
// poses). Prints one table row per fault; asserts the flow and the status,
// not the timing. Label bench (~1 min Release): not a unit test.
//
//   build/host-release/tests/firmware/firmware_fault_suite_bench
#include <linux/can/error.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/model/model.h"
#include "pirouette/socketcan/can_io.h"
#include "pirouette/socketcan/encoder.h"

#include "../hal/sim/sim_test_util.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

constexpr double kRateHz = 30.0;
constexpr uint64_t kFrames = 300; // 10 s of rig time
constexpr uint64_t kBackground = 30;

// Every pose the loop published, in order.
class Observer final : public hal::PoseSink
{
public:
	std::vector<hal::PoseMessage> poses;
	const char *name() const override { return "poses"; }
	Status publish(const hal::PoseMessage &p) override
	{
		poses.push_back(p);
		return Status::ok();
	}
};

// The walker after the background slots; `hook` runs at every slot (inside
// the HAL calls, on the loop's thread): faults switch on and off there.
struct Source : sim::SceneSource {
	std::function<void(uint64_t)> hook;
	sim::BodyShape shape;
	void sceneAt(uint64_t slot, int64_t t, bool background, sim::Scene &out) override
	{
		if (hook)
			hook(slot);
		if (background)
			return;
		sim::Skeleton s = sim::syntheticWalker(double(t - sim::SimWorld::kFirstSlotNs) * 1e-9);
		sim::buildBody(s, shape, out);
	}
};

// A CAN socket whose controller goes bus-off and restarts on command.
class BusOffCanIo final : public socketcan::CanIo
{
public:
	bool busOff = false, announceOff = false, announceRestart = false;
	uint64_t headers = 0;
	std::vector<uint64_t> headerSeqs; // frame sequence of each pose header written
	int open(const char *) override { return 7; }
	int close(int) override { return 0; }
	int write(int, const socketcan::CanFrame &f) override
	{
		if (busOff)
			return -ENOBUFS; // the kernel queue fills while the controller is off the bus
		if (f.id == socketcan::kIdHeader) {
			headers++;
			uint32_t seq = 0;
			std::memcpy(&seq, f.data, 4);
			headerSeqs.push_back(seq);
		}
		return 0;
	}
	int read(int, socketcan::CanFrame &f, bool &err) override
	{
		if (!announceOff && !announceRestart)
			return 0;
		f = socketcan::CanFrame{};
		f.id = announceOff ? CAN_ERR_BUSOFF : CAN_ERR_RESTARTED;
		announceOff = announceRestart = false;
		err = true;
		return 1;
	}
};

struct Outcome {
	firmware::RunReport rep;
	std::vector<hal::PoseMessage> poses;
	std::vector<hal::StatusRecord> records;
	std::string err;
	bool ok = false;
};

struct Case {
	sim::SimConfig sim;
	firmware::FirmwareConfig cfg;
	std::function<void(uint64_t)> hook;
	socketcan::CanIo *canIo = nullptr;
};

Outcome runCase(Case &c, const std::string &model)
{
	Outcome o;
	const common::Rig rig = sim::test::smallRig(3, 160, 120);
	Source src;
	src.hook = c.hook;
	sim::SimWorld world;
	c.sim.backgroundFrames = int(kBackground);
	if (!world.init(rig, c.sim, &src)) {
		o.err = "sim world";
		return o;
	}
	sim::test::startAll(world);
	hal::MonotonicClock perf;
	firmware::BoardIo io;
	io.trigger = &world.trigger();
	io.cameraCount = 3;
	for (int i = 0; i < 3; ++i)
		io.cameras[size_t(i)] = &world.camera(i);
	io.clock = &world.clock();
	io.perfClock = &perf;
	io.canIo = c.canIo;
	c.cfg.tracker.model = model;
	c.cfg.tracker.particles = 50;
	Observer obs;
	firmware::RunOptions opts;
	opts.frames = kFrames;
	opts.observer = &obs;
	opts.onStatus = [&o](const hal::StatusRecord &r) {
		o.records.push_back(r);
	};
	o.ok = firmware::runFirmware(c.cfg, rig, opts, io, o.rep, &o.err);
	o.poses = std::move(obs.poses);
	return o;
}

// First pose at or after frame `from` with all cameras in its set; frames
// after `from` (-1: never).
int64_t framesUntilWhole(const Outcome &o, uint64_t from)
{
	for (const hal::PoseMessage &p : o.poses)
		if (p.frameSeq >= from && p.camerasUsed == p.camerasTotal)
			return int64_t(p.frameSeq - from);
	return -1;
}

uint64_t partial(const Outcome &o)
{
	uint64_t n = 0;
	for (const hal::PoseMessage &p : o.poses)
		n += (p.status & hal::kPosePartialFrameSet) ? 1 : 0;
	return n;
}

void row(const char *fault, const Outcome &o, const std::string &says, const std::string &recover)
{
	std::printf("| %-26s | %5zu / %llu | %6llu | %-52s | %-26s |\n", fault, o.poses.size(),
		    (unsigned long long)kFrames, (unsigned long long)partial(o), says.c_str(), recover.c_str());
}

std::string ms(int64_t frames)
{
	if (frames < 0)
		return "not recovered";
	char b[64];
	std::snprintf(b, sizeof(b), "%lld frames = %.0f ms", (long long)frames, double(frames) * 1000.0 / kRateHz);
	return b;
}

class FaultSuite : public ::testing::Test
{
protected:
	static void SetUpTestSuite()
	{
		model_ = testing::TempDir() + "/faults_" + std::to_string(::getpid()) + ".pmdl";
		image::Diagnostic why;
		ASSERT_TRUE(model::writeModelImage(model::exampleModel(), model_, {}, &why)) << why.message();
		std::printf(
			"| fault                      | poses       | partial | status says                                          | time to recover            |\n");
		std::printf("|---|---|---|---|---|\n");
	}
	static void TearDownTestSuite() { ::unlink(model_.c_str()); }
	static std::string model_;
};
std::string FaultSuite::model_;

TEST_F(FaultSuite, CameraDeadFromTheStart)
{
	Case c;
	c.sim.cameras.resize(3);
	c.sim.cameras[1].dead = { 0, 150 }; // back at slot 150
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames) << "one pose per trigger edge";
	ASSERT_FALSE(o.records.empty());
	// The last 1 Hz record while c1 was dead (the records come on the wall
	// clock: which frames they fall on varies, the dead camera does not).
	const hal::StatusRecord *during = nullptr;
	for (const hal::StatusRecord &r : o.records)
		if (r.frames < 150)
			during = &r;
	ASSERT_NE(during, nullptr);
	EXPECT_FALSE(during->cameras[1].present);
	const int64_t back = framesUntilWhole(o, 150);
	EXPECT_GE(back, 0);
	row("camera dead from the start", o,
	    std::string("c1 present=false, state ") + hal::boxStateName(during->state) + " (frame " +
		    std::to_string(during->frames) + "); partial bit",
	    "c1 back at slot 150: " + ms(back));
}

TEST_F(FaultSuite, CameraDyingMidRun)
{
	Case c;
	c.sim.cameras.resize(3);
	c.sim.cameras[1].dead = { 120, 180 };
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames);
	uint64_t missing = 0;
	for (const hal::PoseMessage &p : o.poses)
		if (p.frameSeq >= 120 && p.frameSeq < 180) {
			missing += p.camerasUsed < p.camerasTotal ? 1 : 0;
			EXPECT_TRUE(p.status & hal::kPosePartialFrameSet) << p.frameSeq;
		}
	EXPECT_EQ(missing, 60u);
	const int64_t back = framesUntilWhole(o, 180);
	EXPECT_GE(back, 0);
	row("camera dying mid-run", o, "partial bit and camerasUsed 2/3 on all 60 poses of the outage",
	    "after the 2 s outage: " + ms(back));
}

TEST_F(FaultSuite, TenPercentRandomDrops)
{
	Case c;
	c.sim.cameras.resize(3);
	for (auto &cam : c.sim.cameras)
		cam.dropProbability = 0.10;
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames);
	EXPECT_GT(partial(o), 0u);
	EXPECT_EQ(o.rep.droppedFrames, [&] {
		uint64_t n = 0;
		for (const hal::PoseMessage &p : o.poses)
			n += p.camerasTotal - p.camerasUsed;
		return n;
	}()) << "every missing frame is counted";
	char says[96];
	std::snprintf(says, sizeof(says), "dropped camera frames %llu (report, status), partial bit",
		      (unsigned long long)o.rep.droppedFrames);
	row("10 % random drops", o, says, "per frame (next set whole)");
}

TEST_F(FaultSuite, LateFrames)
{
	Case c;
	c.sim.cameras.resize(3);
	for (auto &cam : c.sim.cameras) {
		cam.lateProbability = 0.10;
		cam.lateMs = 80.0; // past the 50 ms set timeout
	}
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames);
	EXPECT_GT(partial(o), 0u);
	char says[96];
	std::snprintf(says, sizeof(says), "late frames left out of %llu sets; partial bit",
		      (unsigned long long)o.rep.partialSets);
	row("10 % late frames (80 ms)", o, says, "per frame (stale ones dropped)");
}

TEST_F(FaultSuite, CanBusOff)
{
	BusOffCanIo can;
	Case c;
	c.cfg.can.enabled = true;
	c.cfg.can.mode = firmware::CanOutput::Mode::SocketCan;
	c.canIo = &can;
	c.hook = [&can](uint64_t slot) {
		if (slot == 100) {
			can.busOff = true;
			can.announceOff = true;
		}
		if (slot == 160) {
			can.busOff = false;
			can.announceRestart = true;
		}
	};
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames) << "the loop never waits for the bus";
	int64_t back = -1;
	for (uint64_t seq : can.headerSeqs)
		if (seq >= 160) {
			back = int64_t(seq - 160);
			break;
		}
	EXPECT_GE(back, 0);
	// Poses of the 60 frames off the bus that reached it (the newest, kept in
	// the sink's ring and sent after the restart), and the ones after it.
	uint64_t during = 0, after = 0;
	for (uint64_t seq : can.headerSeqs) {
		during += seq >= 100 && seq < 160 ? 1 : 0;
		after += seq >= 160 ? 1 : 0;
	}
	EXPECT_LE(during, 5u) << "the ring holds 128 frames, 4.9 poses";
	EXPECT_EQ(after, kFrames - 160);
	uint64_t ringDrops = 0;
	for (const firmware::SinkSummary &s : o.rep.sinks)
		if (s.name.find("socketcan") != std::string::npos)
			ringDrops = s.dropped;
	EXPECT_GT(ringDrops, 0u) << "what did not fit is counted";
	char says[160];
	std::snprintf(
		says, sizeof(says),
		"bus_off (CAN state); %llu frames dropped (counted, SinkDrops); %llu of 60 outage poses sent late",
		(unsigned long long)ringDrops, (unsigned long long)during);
	row("CAN bus-off (2 s)", o, says, "first pose on the bus: " + ms(back));
}

TEST_F(FaultSuite, UdpReceiverGone)
{
	// The OSC receiver's port is closed until slot 150, then a receiver binds it.
	const int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
	ASSERT_GE(probe, 0);
	sockaddr_in sa{};
	sa.sin_family = AF_INET;
	sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	ASSERT_EQ(::bind(probe, reinterpret_cast<sockaddr *>(&sa), sizeof(sa)), 0);
	socklen_t len = sizeof(sa);
	ASSERT_EQ(::getsockname(probe, reinterpret_cast<sockaddr *>(&sa), &len), 0);
	const uint16_t port = ntohs(sa.sin_port);
	::close(probe); // nobody listens there now
	int rx = -1;
	Case c;
	c.cfg.osc.enabled = true;
	c.cfg.osc.host = "127.0.0.1";
	c.cfg.osc.port = port;
	c.hook = [&](uint64_t slot) {
		if (slot == 150 && rx < 0) {
			rx = ::socket(AF_INET, SOCK_DGRAM, 0);
			(void)::bind(rx, reinterpret_cast<sockaddr *>(&sa), sizeof(sa));
		}
	};
	Outcome o = runCase(c, model_);
	ASSERT_TRUE(o.ok) << o.err;
	EXPECT_EQ(o.poses.size(), kFrames);
	ASSERT_GE(rx, 0);
	// The first pose bundle the receiver got: its /pirouette/frame sequence
	// (the first argument, an OSC int64, after the 20-byte address and the
	// 8-byte type tags).
	int got = 0;
	int64_t firstSeq = -1;
	uint8_t buf[2048];
	ssize_t n;
	while ((n = ::recv(rx, buf, sizeof(buf), MSG_DONTWAIT)) > 0) {
		got++;
		const char kAddr[] = "/pirouette/frame";
		for (ssize_t i = 0; firstSeq < 0 && i + 56 <= n; ++i)
			if (std::memcmp(buf + i, kAddr, sizeof(kAddr)) == 0) {
				uint64_t v = 0;
				for (int k = 0; k < 8; ++k)
					v = v << 8 | buf[i + 28 + k];
				firstSeq = int64_t(v);
			}
	}
	::close(rx);
	uint64_t errors = 0;
	for (const firmware::SinkSummary &s : o.rep.sinks)
		if (s.name.find("osc") == 0)
			errors = s.errors + s.dropped;
	EXPECT_GT(got, 0) << "the receiver gets bundles once it is back";
	ASSERT_GE(firstSeq, 150);
	char says[128];
	std::snprintf(says, sizeof(says), "nothing to see (UDP has no receiver state): errors+drops %llu",
		      (unsigned long long)errors);
	row("UDP receiver gone (5 s)", o, says, "first pose received: " + ms(firstSeq - 150));
}

} // namespace
