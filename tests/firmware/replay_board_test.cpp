// SPDX-License-Identifier: Apache-2.0
// The replay board end to end, in every build (host, and aarch64 / armhf
// under qemu): a recording in tests/data (4 cameras at 96x72, PNGs decoded by
// libspng) -> the real tracking pipeline (the demo's jumping-jack model, 50
// particles, seed 1) -> candump log and OSC. The poses in the candump log
// must equal the committed host run (tests/data/replay/jj4_poses.candump)
// line for line, so a build on another architecture tracks as the host
// does: the header, time and status of every pose exactly, and each angle,
// position and quaternion value within kToleranceSteps (1) step of its CAN
// resolution (0.1 mrad, 0.5 mm, 1/8192). On x86-64 the run is bit-identical
// to the golden; on aarch64 (with -ffp-contract=off, toolchain/cross-debian.cmake)
// 12 of the 1040 lines are one step off: values within rounding noise of a
// quantisation boundary (glibc's libm and the Eigen/OpenCV vector paths
// differ per architecture in the last bits). A tracker that diverged
// (another resampling outcome, another pose) is many steps off and fails.
// What depends on the wall clock is left out: the 1 Hz status frames
// (PIR_STATUS, 0x340) and the deadline-miss bit of each pose's status;
// every other bit of every line is compared.
// PIROUETTE_WRITE_GOLDEN=FILE writes the log of this run (host: the golden).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

const std::string kData = PIROUETTE_TEST_DATA_DIR "/replay/";
constexpr int kToleranceSteps = 1;

std::vector<std::string> poseLines(const std::string &path)
{
	std::vector<std::string> out;
	std::ifstream in(path);
	std::string line;
	while (std::getline(in, line)) {
		if (line.find(" 340#") != std::string::npos)
			continue;
		// PIR_POSE_HEADER: the deadline-miss bit (kPoseDeadlineMiss, 0x10 of
		// the Status low byte, data byte 4) depends on the wall clock.
		const size_t h = line.find(" 300#");
		if (h != std::string::npos && line.size() >= h + 5 + 10) {
			char *digit = &line[h + 5 + 8];
			const int hi = *digit >= 'A' ? *digit - 'A' + 10 : *digit - '0';
			*digit = "0123456789ABCDEF"[hi & ~1];
		}
		out.push_back(line);
	}
	return out;
}

// How far two candump lines are apart, in steps of their signals: the
// three 16-bit values of the root position (0x302), joint angle (0x310..)
// and joint position (0x320..) frames, the four 14-bit quaternion values of
// 0x303. Any other difference (another frame, id, time, sequence counter,
// header, status) counts as far apart (1000).
int signalSteps(const std::string &a, const std::string &b)
{
	const size_t ha = a.find('#'), hb = b.find('#');
	if (ha == std::string::npos || ha < 3 || ha != hb || a.size() != b.size() || a.size() != ha + 17 ||
	    a.compare(0, ha, b, 0, hb) != 0)
		return 1000;
	const unsigned id = unsigned(std::stoul(a.substr(ha - 3, 3), nullptr, 16));
	auto raw = [](const std::string &l, size_t h) {
		uint64_t v = 0;
		for (int i = 7; i >= 0; --i)
			v = v << 8 | uint64_t(std::stoul(l.substr(h + 1 + size_t(i) * 2, 2), nullptr, 16));
		return v;
	};
	const uint64_t va = raw(a, ha), vb = raw(b, hb);
	auto field = [](uint64_t v, int lo, int n) {
		int64_t x = int64_t((v >> lo) & ((uint64_t(1) << n) - 1));
		return (x >> (n - 1)) ? x - (int64_t(1) << n) : x;
	};
	std::vector<std::pair<int, int>> f;
	if (id == 0x302 || (id >= 0x310 && id <= 0x316) || (id >= 0x320 && id <= 0x32e))
		f = { { 8, 16 }, { 24, 16 }, { 40, 16 } };
	else if (id == 0x303)
		f = { { 8, 14 }, { 22, 14 }, { 36, 14 }, { 50, 14 } };
	else
		return 1000;
	uint64_t covered = 0;
	int worst = 0;
	for (const auto &[lo, n] : f) {
		worst = std::max(worst, int(std::llabs(field(va, lo, n) - field(vb, lo, n))));
		covered |= ((uint64_t(1) << n) - 1) << lo;
	}
	return (va & ~covered) == (vb & ~covered) ? worst : 1000; // sequence counter and the rest exact
}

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
		if (::bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof(a)) == 0) {
			socklen_t len = sizeof(a);
			(void)getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len);
			port = ntohs(a.sin_port);
		}
	}
	~Receiver() { ::close(fd); }
	int drain()
	{
		char buf[65536];
		int n = 0;
		while (::recv(fd, buf, sizeof(buf), 0) > 0)
			n++;
		return n;
	}
};

} // namespace

TEST(ReplayBoard, RunsTheRecordingEndToEndWithTheHostsPoses)
{
	std::string err;
	firmware::FirmwareConfig cfg;
	ASSERT_TRUE(firmware::loadFirmwareConfig(std::string(PIROUETTE_SOURCE_DIR) + "/config/firmware/sim.yaml", cfg,
						 &err))
		<< err;
	common::Rig rig;
	ASSERT_TRUE(common::loadRig(kData + "jj4/rig.yaml", rig, &err)) << err;
	Receiver rx;
	ASSERT_NE(rx.port, 0);
	const std::string log = testing::TempDir() + "/replay_board_" + std::to_string(::getpid()) + ".candump";
	cfg.can.enabled = true;
	cfg.can.logPath = log;
	cfg.osc.port = rx.port;
	cfg.tracker.particles = 50;
	cfg.tracker.seed = 1;

	firmware::RunOptions opts;
	opts.recordingDir = kData + "jj4";
	opts.modelPath = kData + "jj13.pmdl";
	std::unique_ptr<firmware::BoardRoot> root = firmware::makeReplayBoard();
	ASSERT_NE(root, nullptr);
	firmware::BoardIo io;
	ASSERT_TRUE(root->build(cfg, rig, opts, io, &err)) << err;
	firmware::RunReport rep;
	rep.board = root->name();
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	printf("%s", firmware::formatReport(rep).c_str());

	// Frames in: every recorded frame set, all four cameras, none refused.
	EXPECT_EQ(rep.board, "replay");
	EXPECT_EQ(rep.frames, 40u);
	EXPECT_EQ(rep.partialSets, 0u);
	EXPECT_EQ(rep.droppedFrames, 0u);
	EXPECT_EQ(rep.processErrors, 0u);
	ASSERT_EQ(rep.cameras.size(), 4u);
	EXPECT_EQ(rep.cameras[0], "office0=replay");
	// OSC out: a bundle per pose reached the receiver.
	EXPECT_GE(rx.drain(), 40);
	for (const firmware::SinkSummary &s : rep.sinks) {
		EXPECT_EQ(s.published, 40u) << s.name;
		EXPECT_EQ(s.errors, 0u) << s.name;
	}
	// CAN out: 26 frames per pose, equal to the host's run.
	const std::vector<std::string> got = poseLines(log);
	if (const char *g = std::getenv("PIROUETTE_WRITE_GOLDEN")) {
		std::ofstream out(g);
		for (const std::string &l : got)
			out << l << "\n";
	}
	const std::vector<std::string> want = poseLines(kData + "jj4_poses.candump");
	ASSERT_EQ(want.size(), 40u * 26u) << "golden file";
	ASSERT_EQ(got.size(), want.size());
	size_t differ = 0, beyond = 0, first = got.size();
	for (size_t i = 0; i < got.size(); ++i) {
		if (got[i] == want[i])
			continue;
		differ++;
		if (signalSteps(got[i], want[i]) > kToleranceSteps) {
			beyond++;
			first = std::min(first, i);
		}
	}
	printf("CAN lines equal to the host's: %zu of %zu; %zu differ by at most %d step of a signal\n",
	       got.size() - differ, got.size(), differ - beyond, kToleranceSteps);
	EXPECT_EQ(beyond, 0u) << "first difference beyond " << kToleranceSteps << " step at line " << first + 1
			      << ":\n  got  " << (first < got.size() ? got[first] : "") << "\n  host "
			      << (first < got.size() ? want[first] : "");
	::unlink(log.c_str());
}

TEST(ReplayBoard, RefusesARunWithoutARecordingAndAForeignRig)
{
	std::string err;
	firmware::FirmwareConfig cfg;
	ASSERT_TRUE(firmware::loadFirmwareConfig(std::string(PIROUETTE_SOURCE_DIR) + "/config/firmware/sim.yaml", cfg,
						 &err))
		<< err;
	common::Rig rig;
	ASSERT_TRUE(common::loadRig(std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/sim5.yaml", rig, &err)) << err;
	firmware::RunOptions opts;
	firmware::BoardIo io;
	EXPECT_FALSE(firmware::makeReplayBoard()->build(cfg, rig, opts, io, &err));
	EXPECT_NE(err.find("no recording"), std::string::npos) << err;
	opts.recordingDir = kData + "jj4";
	firmware::BoardIo io2;
	EXPECT_FALSE(firmware::makeReplayBoard()->build(cfg, rig, opts, io2, &err));
	EXPECT_NE(err.find("rig.yaml has 4 cameras, the --rig has 5"), std::string::npos) << err;
}
