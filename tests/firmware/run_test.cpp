// SPDX-License-Identifier: Apache-2.0
// `pirouette run` on the sim board: a tiny recording (sim world -> capture())
// replayed through the replay Trigger/Cameras on a virtual clock, the model
// engineer's exampleModel(), poses to a candump log and to OSC over UDP
// loopback. Checks what left the box. (The linux board and the signature
// checks are in board_test.cpp, which runs on the ARM presets too.)
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/model/model.h"
#include "pirouette/replay/writer.h"
#include "pirouette/socketcan/encoder.h"

#include "../hal/sim/sim_test_util.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;
namespace fs = std::filesystem;

namespace {

std::string tmp(const char *name) { return testing::TempDir() + "/fwrun_" + name + "_" + std::to_string(::getpid()); }

constexpr uint64_t kBackground = 22; // the evidence stage learns its background from 20
constexpr uint64_t kSlots = 30;

void makeRecording(const std::string &dir)
{
	sim::SimWorld world;
	sim::test::WalkerSource src;
	sim::SimConfig cfg;
	cfg.backgroundFrames = kBackground;
	ASSERT_TRUE(world.init(sim::test::smallRig(3, 96, 72), cfg, &src).isOk());
	sim::test::startAll(world);
	hal::Camera *cams[3] = { &world.camera(0), &world.camera(1), &world.camera(2) };
	replay::RecordingWriter w;
	std::string err;
	ASSERT_TRUE(w.begin(dir, world.rig(), true, &err).isOk()) << err;
	replay::CaptureOptions co;
	co.slots = kSlots;
	co.backgroundSlots = kBackground;
	replay::CaptureStats st;
	struct NoHook : replay::CaptureHook {
		bool onRow(uint64_t, uint64_t, bool, replay::RecordingWriter &) override { return true; }
	} hook;
	ASSERT_TRUE(replay::capture(world.trigger(), cams, 3, world.clock(), co, w, &hook, st, &err).isOk()) << err;
	replay::RecordingMeta meta;
	meta.generator = "firmware_run_test";
	ASSERT_TRUE(w.finish(meta, &err).isOk()) << err;
}

// A UDP receiver on 127.0.0.1, ephemeral port.
struct Receiver {
	int fd = -1;
	uint16_t port = 0;
	Receiver()
	{
		fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
		int big = 1 << 20;
		(void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
		sockaddr_in a{};
		a.sin_family = AF_INET;
		a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
		a.sin_port = 0;
		if (::bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof(a)) == 0) {
			socklen_t len = sizeof(a);
			(void)getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len);
			port = ntohs(a.sin_port);
		}
	}
	~Receiver() { ::close(fd); }
	// Datagrams waiting that are OSC bundles.
	int bundles(int &other)
	{
		int n = 0;
		other = 0;
		uint8_t buf[2048];
		for (;;) {
			const ssize_t r = ::recv(fd, buf, sizeof(buf), 0);
			if (r < 0)
				break;
			if (r >= 16 && memcmp(buf, "#bundle", 8) == 0)
				n++;
			else
				other++;
		}
		return n;
	}
};

} // namespace

TEST(FirmwareRun, SimBoardEmitsEveryPoseToCandumpAndOsc)
{
	const std::string rec = tmp("rec");
	makeRecording(rec);
	if (HasFatalFailure())
		return;
	const std::string modelPath = tmp("model") + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) << why.message();

	Receiver rx;
	ASSERT_NE(rx.port, 0);
	firmware::FirmwareConfig cfg;
	std::string err;
	ASSERT_TRUE(firmware::loadFirmwareConfig(std::string(PIROUETTE_SOURCE_DIR) + "/config/firmware/sim.yaml", cfg,
						 &err))
		<< err;
	const std::string log = tmp("poses") + ".candump";
	cfg.can.logPath = log;
	cfg.osc.port = rx.port;
	cfg.tracker.particles = 50;

	common::Rig rig;
	ASSERT_TRUE(common::loadRig(rec + "/rig.yaml", rig, &err)) << err;
	firmware::RunOptions opts;
	opts.recordingDir = rec;
	opts.modelPath = modelPath;
	auto root = firmware::makeSimBoard();
	ASSERT_TRUE(root);
	firmware::BoardIo io;
	ASSERT_TRUE(root->build(cfg, rig, opts, io, &err)) << err;
	firmware::RunReport rep;
	rep.board = root->name();
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	printf("%s", firmware::formatReport(rep).c_str());

	EXPECT_EQ(rep.frames, kSlots);
	EXPECT_EQ(rep.poses, kSlots); // every frame set gives a pose (lost or not)
	ASSERT_EQ(rep.sinks.size(), 2u);
	EXPECT_EQ(rep.sinks[0].published, kSlots);
	EXPECT_EQ(rep.sinks[1].published, kSlots);
	EXPECT_EQ(rep.sinks[0].errors + rep.sinks[1].errors, 0u);
	EXPECT_EQ(rep.cameras.size(), 3u);
	ASSERT_EQ(rep.stages.size(), size_t(firmware::Series::Count));
	EXPECT_EQ(rep.stages[0].count, kSlots); // acquire

	// The candump log decodes to one 26-frame pose per frame set, in order.
	std::ifstream in(log);
	ASSERT_TRUE(in) << log;
	std::string line;
	int lines = 0, headers = 0, status = 0;
	while (std::getline(in, line)) {
		char ifname[16];
		unsigned id = 0;
		double t = 0;
		ASSERT_EQ(sscanf(line.c_str(), "(%lf) %15s %x#", &t, ifname, &id), 3) << line;
		EXPECT_STREQ(ifname, "can0");
		lines++;
		headers += id == socketcan::kIdHeader;
		status += id == socketcan::kIdStatus;
	}
	EXPECT_EQ(headers, int(kSlots));
	// Besides the poses, the 1 Hz status frame (the first at the first set).
	EXPECT_GE(status, 1);
	EXPECT_EQ(status, int(rep.statusRecords));
	EXPECT_EQ(lines, int(kSlots) * socketcan::kFramesPerPose + status);

	// The pose bundles, and one <root>/status bundle per status record.
	int other = 0;
	EXPECT_EQ(rx.bundles(other), int(kSlots) + int(rep.statusRecords));
	EXPECT_EQ(other, 0);

	fs::remove_all(rec);
	::unlink(modelPath.c_str());
	::unlink(log.c_str());
}

TEST(FirmwareRun, FramesLimitStopsEarly)
{
	const std::string rec = tmp("rec2");
	makeRecording(rec);
	if (HasFatalFailure())
		return;
	const std::string modelPath = tmp("model2") + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) << why.message();
	firmware::FirmwareConfig cfg;
	cfg.can.enabled = true;
	cfg.can.logPath = tmp("poses2") + ".candump";
	cfg.tracker.particles = 20;
	common::Rig rig;
	std::string err;
	ASSERT_TRUE(common::loadRig(rec + "/rig.yaml", rig, &err)) << err;
	firmware::RunOptions opts;
	opts.recordingDir = rec;
	opts.modelPath = modelPath;
	opts.frames = 5;
	auto root = firmware::makeSimBoard();
	firmware::BoardIo io;
	ASSERT_TRUE(root->build(cfg, rig, opts, io, &err)) << err;
	firmware::RunReport rep;
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	EXPECT_EQ(rep.frames, 5u);
	EXPECT_EQ(rep.sinks.at(0).published, 5u);
	fs::remove_all(rec);
	::unlink(modelPath.c_str());
	::unlink(cfg.can.logPath.c_str());
}

TEST(FirmwareRun, SimBoardErrors)
{
	firmware::FirmwareConfig cfg;
	common::Rig rig = sim::test::smallRig(2, 96, 72);
	firmware::RunOptions opts;
	std::string err;
	firmware::BoardIo io;
	auto root = firmware::makeSimBoard();
	EXPECT_FALSE(root->build(cfg, rig, opts, io, &err));
	EXPECT_NE(err.find("--recording"), std::string::npos) << err;
	opts.recordingDir = "/nonexistent/recording";
	auto root2 = firmware::makeSimBoard();
	EXPECT_FALSE(root2->build(cfg, rig, opts, io, &err));
	EXPECT_NE(err.find("/nonexistent/recording"), std::string::npos) << err;
}

// Live: no recording, the simulated rig renders sim.clip as the loop asks for
// frames; the run ends with the clip.
firmware::FirmwareConfig liveConfig()
{
	firmware::FirmwareConfig cfg;
	cfg.sim.clip = std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/01_01_30.bvh";
	cfg.sim.frames = 4;
	cfg.sim.backgroundFrames = int(kBackground);
	cfg.can.enabled = true;
	cfg.can.logPath = tmp("live") + ".candump";
	cfg.tracker.particles = 20;
	return cfg;
}

TEST(FirmwareRun, LiveSimBoardRendersTheClipUntilItsEnd)
{
	const std::string modelPath = tmp("model3") + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) << why.message();
	for (bool asf : { false, true }) {
		firmware::FirmwareConfig cfg = liveConfig();
		if (asf) {
			cfg.sim.clip = std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/131.asf";
			cfg.sim.amc = std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/131_04_60.amc";
			cfg.sim.frames = 2;
		}
		const common::Rig rig = sim::test::smallRig(3, 96, 72);
		firmware::RunOptions opts;
		opts.modelPath = modelPath;
		auto root = firmware::makeSimBoard();
		firmware::BoardIo io;
		std::string err;
		ASSERT_TRUE(root->build(cfg, rig, opts, io, &err)) << err;
		EXPECT_EQ(io.cameraNames[0], "c0=sim");
		firmware::RunReport rep;
		rep.board = root->name();
		ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
		if (!asf)
			printf("%s", firmware::formatReport(rep).c_str());
		EXPECT_EQ(rep.frames, kBackground + cfg.sim.frames);
		EXPECT_EQ(rep.sinks.at(0).published, rep.frames);
		EXPECT_EQ(rep.partialSets, 0u);
		EXPECT_EQ(rep.edgeTimeouts, 0u);
		::unlink(cfg.can.logPath.c_str());
	}
	::unlink(modelPath.c_str());
}

TEST(FirmwareRun, LiveSimBoardErrorsNameTheField)
{
	const common::Rig rig = sim::test::smallRig(2, 96, 72);
	struct Case {
		void (*edit)(firmware::FirmwareConfig &);
		const char *expected;
	};
	const Case cases[] = {
		{ [](firmware::FirmwareConfig &c) { c.sim.clip.clear(); }, "no source: set sim.clip" },
		{ [](firmware::FirmwareConfig &c) { c.sim.clip = "/nonexistent/walk.bvh"; },
		  "sim.clip: cannot read '/nonexistent/walk.bvh'" },
		{ [](firmware::FirmwareConfig &c) {
			 c.sim.clip = std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/05.asf";
			 c.sim.amc = "/nonexistent/05_02.amc";
		 },
		  "sim.amc: cannot read '/nonexistent/05_02.amc'" },
		{ [](firmware::FirmwareConfig &c) {
			 c.sim.clip = std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/README.md";
		 },
		  "sim.clip: " },
		{ [](firmware::FirmwareConfig &c) { c.sim.faults = "/nonexistent/faults.yaml"; }, "sim.faults: " },
	};
	for (const Case &k : cases) {
		firmware::FirmwareConfig cfg = liveConfig();
		k.edit(cfg);
		firmware::BoardIo io;
		std::string err;
		EXPECT_FALSE(firmware::makeSimBoard()->build(cfg, rig, {}, io, &err));
		EXPECT_NE(err.find(k.expected), std::string::npos) << err;
	}
}

// The sim board with every trigger pulse missed: the run neither spins
// forever nor ignores --frames; it ends once the trigger is lost and the N
// trigger periods have passed, with the outage in the report.
TEST(FirmwareRun, AllTriggersMissedEndsTheBoundedRunWithTheOutageReported)
{
	const std::string modelPath = tmp("model4") + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) << why.message();
	firmware::FirmwareConfig cfg = liveConfig();
	cfg.sim.faults = tmp("nopulse") + ".yaml";
	{
		std::ofstream f(cfg.sim.faults);
		f << "%YAML:1.0\n---\ntrigger:\n  miss_probability: 1.0\n";
	}
	const common::Rig rig = sim::test::smallRig(3, 96, 72);
	firmware::RunOptions opts;
	opts.modelPath = modelPath;
	opts.frames = 10;
	auto root = firmware::makeSimBoard();
	firmware::BoardIo io;
	std::string err;
	ASSERT_TRUE(root->build(cfg, rig, opts, io, &err)) << err;
	firmware::RunReport rep;
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	EXPECT_EQ(rep.frames, 0u);
	EXPECT_EQ(rep.triggerOutages, 1u);
	// Lost after 1 s of 100 ms edge timeouts (the loop's triggerLossNs).
	EXPECT_GE(rep.edgeTimeouts, 10u);
	EXPECT_LE(rep.edgeTimeouts, 11u);
	EXPECT_NE(firmware::formatReport(rep).find("trigger outages 1"), std::string::npos);
	::unlink(cfg.sim.faults.c_str());
	::unlink(cfg.can.logPath.c_str());
	::unlink(modelPath.c_str());
}
