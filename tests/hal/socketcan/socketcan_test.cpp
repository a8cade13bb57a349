// SPDX-License-Identifier: Apache-2.0
#include <fcntl.h>
#include <linux/can/error.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/socketcan/sinks.h"

#include "dbc_reader.h"
#include "manual_clock.h"

namespace pirouette::socketcan {
namespace {

using test::Dbc;

const std::string kDbcPath = std::string(PIROUETTE_SOURCE_DIR) + "/config/can/pirouette.dbc";

// The test's own names (from the DBC and the eval-joint order), not the encoder's.
const char *const kJointSignal[15] = { "Pelvis", "Thorax", "Head",   "LShoulder", "RShoulder",
				       "LElbow", "RElbow", "LWrist", "RWrist",    "LHip",
				       "RHip",   "LKnee",  "RKnee",  "LAnkle",    "RAnkle" };

hal::PoseMessage samplePose()
{
	hal::PoseMessage p;
	p.frameSeq = 0x1'2345'6789ull;
	p.exposureMidNs = 5'000'123'456'789ll;
	p.publishNs = p.exposureMidNs + 12'345'000;
	p.status = hal::kPoseTracking | hal::kPosePartialFrameSet;
	p.confidence = 0.83f;
	p.rootPositionMm[0] = 1234.5f;
	p.rootPositionMm[1] = 987.25f;
	p.rootPositionMm[2] = -2500.f;
	float n = std::sqrt(0.9f * 0.9f + 0.1f * 0.1f + 0.3f * 0.3f + 0.2f * 0.2f);
	p.rootQuat[0] = 0.9f / n;
	p.rootQuat[1] = -0.1f / n;
	p.rootQuat[2] = 0.3f / n;
	p.rootQuat[3] = 0.2f / n;
	for (int i = 0; i < hal::PoseMessage::kJointAngles; ++i)
		p.jointAnglesRad[i] = -3.0f + 0.31f * static_cast<float>(i);
	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j)
		for (int k = 0; k < 3; ++k)
			p.jointsMm[j][k] = -1500.f + 97.3f * static_cast<float>(j) + 311.1f * static_cast<float>(k);
	p.camerasUsed = 3;
	p.camerasTotal = 4;
	return p;
}

// Decodes a pose's frames with the DBC and checks them against the pose.
void expectDecodesTo(const Dbc &dbc, const CanFrame *frames, int n, const hal::PoseMessage &p)
{
	std::map<std::string, double> v;
	for (int i = 0; i < n; ++i) {
		ASSERT_NE(dbc.byId(frames[i].id), nullptr) << std::hex << frames[i].id;
		ASSERT_EQ(frames[i].len, dbc.byId(frames[i].id)->dlc);
		auto d = dbc.decode(frames[i].id, frames[i].data, frames[i].len);
		if (frames[i].id != 0x300) {
			EXPECT_EQ(d.at("Seq8"), static_cast<double>(p.frameSeq & 0xff)) << dbc.byId(frames[i].id)->name;
		}
		for (auto &kv : d)
			v[dbc.byId(frames[i].id)->name + "." + kv.first] = kv.second;
	}
	EXPECT_EQ(v.at("PIR_POSE_HEADER.FrameSeq"), static_cast<double>(p.frameSeq & 0xffffffffu));
	EXPECT_EQ(v.at("PIR_POSE_HEADER.Status"), static_cast<double>(p.status));
	EXPECT_NEAR(v.at("PIR_POSE_HEADER.Confidence"), p.confidence, 0.002);
	EXPECT_EQ(v.at("PIR_POSE_HEADER.CamerasUsed"), p.camerasUsed);
	EXPECT_EQ(v.at("PIR_POSE_HEADER.CamerasTotal"), p.camerasTotal);
	EXPECT_EQ(v.at("PIR_POSE_TIME.ExposureMidUs"),
		  static_cast<double>(static_cast<uint64_t>(p.exposureMidNs / 1000) & 0xffffffffu));
	EXPECT_NEAR(v.at("PIR_POSE_TIME.LatencyUs"), (p.publishNs - p.exposureMidNs) / 1000.0, 0.5);
	const char *axes[3] = { "X", "Y", "Z" };
	for (int k = 0; k < 3; ++k)
		EXPECT_NEAR(v.at(std::string("PIR_ROOT_POS.Root") + axes[k]), p.rootPositionMm[k], 0.25);
	const char *q[4] = { "W", "X", "Y", "Z" };
	for (int k = 0; k < 4; ++k)
		EXPECT_NEAR(v.at(std::string("PIR_ROOT_QUAT.Quat") + q[k]), p.rootQuat[k], 1.0 / 16384 + 1e-7);
	for (int a = 0; a < hal::PoseMessage::kJointAngles; ++a) {
		const std::string key = "PIR_ANGLES_" + std::to_string(a / 3) + ".Angle" + std::to_string(a);
		ASSERT_TRUE(v.count(key)) << key;
		EXPECT_NEAR(v.at(key), p.jointAnglesRad[a], 0.00005 + 1e-6) << key;
	}
	const char *msgJoint[15] = { "PELVIS",  "THORAX",  "HEAD",    "L_SHOULDER", "R_SHOULDER",
				     "L_ELBOW", "R_ELBOW", "L_WRIST", "R_WRIST",    "L_HIP",
				     "R_HIP",   "L_KNEE",  "R_KNEE",  "L_ANKLE",    "R_ANKLE" };
	for (int j = 0; j < 15; ++j)
		for (int k = 0; k < 3; ++k) {
			std::string key = std::string("PIR_JOINT_") + msgJoint[j] + "." + kJointSignal[j] + axes[k];
			ASSERT_TRUE(v.count(key)) << key;
			EXPECT_NEAR(v.at(key), p.jointsMm[j][k], 0.25) << key;
		}
}

TEST(CanDbc, FileIsWellFormed)
{
	Dbc dbc = Dbc::load(kDbcPath);
	EXPECT_EQ(dbc.messages().size(), static_cast<size_t>(kFramesPerPose) + 1) << "26 pose frames + PIR_STATUS";
	ASSERT_NE(dbc.byId(kIdStatus), nullptr);
	for (auto &[id, m] : dbc.messages()) {
		EXPECT_LE(id, 0x7ffu) << "11-bit identifiers";
		EXPECT_EQ(m.dlc, 8u);
		uint64_t used = 0;
		for (auto &s : m.signals) {
			ASSERT_TRUE(s.intel) << s.name;
			ASSERT_LE(s.start + s.length, 64u) << m.name << "." << s.name;
			uint64_t mask = (s.length == 64 ? ~0ull : ((1ull << s.length) - 1)) << s.start;
			EXPECT_EQ(used & mask, 0u) << m.name << "." << s.name << " overlaps";
			used |= mask;
		}
	}
}

// One bitrate, in one place: the DBC's Baudrate attribute (the firmware
// configs are checked against it in tests/firmware/config_test.cpp), and a
// cycle time on every message so tools learn the pose rate from the file.
TEST(CanDbc, BitrateAndCycleTimesAreDeclared)
{
	Dbc dbc = Dbc::load(kDbcPath);
	ASSERT_TRUE(dbc.attributes().count("Baudrate"));
	const long baud = std::stol(dbc.attributes().at("Baudrate"));
	EXPECT_TRUE(baud == 125000 || baud == 250000 || baud == 500000 || baud == 1000000) << baud;
	// 26 frames of at most 135 bits per pose at the cycle time must fit the bus
	// (docs/hardware.md, "Bus load") with half of it to spare.
	const std::string poseCycle = dbc.byId(kIdHeader)->attributes.at("GenMsgCycleTime");
	for (auto &[id, m] : dbc.messages()) {
		ASSERT_TRUE(m.attributes.count("GenMsgCycleTime")) << m.name;
		const long ms = std::stol(m.attributes.at("GenMsgCycleTime"));
		EXPECT_GT(ms, 0) << m.name;
		if (id == kIdStatus)
			EXPECT_EQ(ms, 1000) << "the health record is sent once per second";
		else
			EXPECT_EQ(m.attributes.at("GenMsgCycleTime"), poseCycle)
				<< m.name << ": every frame of a pose is sent at the pose rate";
	}
	EXPECT_LE(kFramesPerPose * 135.0 / (std::stol(poseCycle) * 1e-3) + 135.0, 0.5 * baud);
}

// The health frame through the independent DBC reader.
TEST(CanDbc, StatusFrameDecodesWithTheDbc)
{
	Dbc dbc = Dbc::load(kDbcPath);
	hal::StatusRecord r;
	r.state = hal::BoxState::NoTrigger;
	r.modelSlot = 'B';
	r.signatureState = 1;
	r.fps = 29.97f;
	r.cameraCount = 5;
	for (int i = 0; i < 4; ++i)
		r.cameras[i].present = true;
	r.deadlineMisses = 65536 + 17;
	r.skippedTriggerSlots = 4096 * 3 + 9;
	r.canState = 2;
	r.uptimeS = 7 * 60 + 59;
	CanFrame f;
	encodeStatus(r, f);
	ASSERT_EQ(f.id, kIdStatus);
	auto d = dbc.decode(f.id, f.data, f.len);
	EXPECT_EQ(d.at("State"), 4);
	EXPECT_EQ(d.at("ModelSlot"), 2);
	EXPECT_EQ(d.at("SignatureVerified"), 1);
	EXPECT_NEAR(d.at("Fps"), 30.0, 1e-9);
	EXPECT_EQ(d.at("CamerasPresent"), 4);
	EXPECT_EQ(d.at("CamerasTotal"), 5);
	EXPECT_EQ(d.at("DeadlineMisses"), 17);
	EXPECT_EQ(d.at("SkippedTriggerSlots"), 9);
	EXPECT_EQ(d.at("CanState"), 2);
	EXPECT_EQ(d.at("UptimeMin"), 8);
	r.uptimeS = 1000000;
	encodeStatus(r, f);
	EXPECT_EQ(dbc.decode(f.id, f.data, f.len).at("UptimeMin"), 255) << "saturates";
}

TEST(CanDbc, EncoderFramesDecodeWithTheDbc)
{
	Dbc dbc = Dbc::load(kDbcPath);
	hal::PoseMessage p = samplePose();
	CanFrame frames[kFramesPerPose];
	encodePose(p, 300, frames);
	expectDecodesTo(dbc, frames, kFramesPerPose, p);
	auto health = dbc.decode(0x302, frames[2].data, 8);
	EXPECT_EQ(health.at("SinkDrops"), 300 % 256);
	// Frames go out in ID order.
	for (int i = 1; i < kFramesPerPose; ++i)
		EXPECT_GT(frames[i].id, frames[i - 1].id);
}

TEST(CanDbc, OutOfRangeValuesSaturate)
{
	Dbc dbc = Dbc::load(kDbcPath);
	hal::PoseMessage p = samplePose();
	p.rootPositionMm[0] = 1e6f;
	p.rootPositionMm[1] = -1e6f;
	p.rootPositionMm[2] = std::nanf("");
	p.rootQuat[0] = 1.0f; // 8192 raw would overflow 14 bits
	p.confidence = 7.f;
	p.publishNs = p.exposureMidNs + 100'000'000'000ll;
	p.camerasTotal = 40;
	CanFrame frames[kFramesPerPose];
	encodePose(p, 0, frames);
	auto pos = dbc.decode(0x302, frames[2].data, 8);
	EXPECT_EQ(pos.at("RootX"), 16383.5);
	EXPECT_EQ(pos.at("RootY"), -16384);
	EXPECT_EQ(pos.at("RootZ"), 0) << "NaN sends 0";
	auto quat = dbc.decode(0x303, frames[3].data, 8);
	EXPECT_NEAR(quat.at("QuatW"), 1.0, 1.0 / 8192 + 1e-9);
	auto hdr = dbc.decode(0x300, frames[0].data, 8);
	EXPECT_NEAR(hdr.at("Confidence"), 1.02, 1e-9);
	EXPECT_EQ(hdr.at("CamerasTotal"), 15);
	auto t = dbc.decode(0x301, frames[1].data, 8);
	EXPECT_EQ(t.at("LatencyUs"), 16777215);
}

// A fake CAN_RAW socket: a device queue of `capacity` frames drained by
// `txDone()`, scripted error frames, scripted errnos.
class FakeCanIo : public CanIo
{
public:
	int open(const char *ifname) override
	{
		++opens;
		if (!up || std::string(ifname) != "can0")
			return -ENODEV;
		return 7;
	}
	int close(int) override
	{
		++closes;
		return 0;
	}
	int write(int, const CanFrame &f) override
	{
		if (!errnos.empty()) {
			int e = errnos.front();
			errnos.pop_front();
			return -e;
		}
		if (txQueue >= capacity)
			return -ENOBUFS;
		++txQueue;
		sent.push_back(f);
		return 0;
	}
	int read(int, CanFrame &f, bool &err) override
	{
		if (errorFrames.empty())
			return 0;
		f = CanFrame{};
		f.id = errorFrames.front();
		errorFrames.pop_front();
		err = true;
		return 1;
	}
	void txDone() { txQueue = 0; }

	bool up = true;
	size_t capacity = 1000;
	size_t txQueue = 0;
	int opens = 0, closes = 0;
	std::deque<int> errnos;
	std::deque<uint32_t> errorFrames;
	std::vector<CanFrame> sent;
};

TEST(SocketCanSink, SendsEveryFrameOfAPose)
{
	FakeCanIo io;
	hal::test::ManualClock clock;
	SocketCanSink sink(io, clock, CanSinkOptions{});
	hal::PoseMessage p = samplePose();
	EXPECT_EQ(sink.publish(p).code(), -EBUSY) << "not open";
	ASSERT_TRUE(sink.open());
	ASSERT_TRUE(sink.publish(p));
	ASSERT_EQ(io.sent.size(), static_cast<size_t>(kFramesPerPose));
	expectDecodesTo(Dbc::load(kDbcPath), io.sent.data(), kFramesPerPose, p);
	EXPECT_EQ(sink.stats().framesSent, static_cast<uint64_t>(kFramesPerPose));
	EXPECT_EQ(sink.queued(), 0u);
}

TEST(SocketCanSink, FullDeviceQueueNeverBlocksAndDropsOldest)
{
	FakeCanIo io;
	io.capacity = 10;
	hal::test::ManualClock clock;
	SocketCanSink sink(io, clock, CanSinkOptions{});
	ASSERT_TRUE(sink.open());
	hal::PoseMessage p = samplePose();
	ASSERT_TRUE(sink.publish(p));
	EXPECT_EQ(io.sent.size(), 10u);
	EXPECT_EQ(sink.queued(), 16u);
	EXPECT_GE(sink.stats().noBuffers, 1u);
	io.txDone();
	ASSERT_TRUE(sink.service());
	EXPECT_EQ(io.sent.size(), 20u);
	// Now the bus is stuck: poses pile up to the ring's capacity, then the
	// oldest frames go.
	for (int i = 0; i < 10; ++i) {
		p.frameSeq++;
		ASSERT_TRUE(sink.publish(p));
	}
	EXPECT_EQ(sink.queued(), kQueueFrames);
	EXPECT_EQ(sink.stats().framesDropped, 6u + 10u * kFramesPerPose - kQueueFrames);
	// The bus frees up: the newest pose's frames are the last out, complete.
	io.capacity = 1000;
	ASSERT_TRUE(sink.service());
	ASSERT_GE(io.sent.size(), static_cast<size_t>(kFramesPerPose));
	const CanFrame *last = io.sent.data() + io.sent.size() - kFramesPerPose;
	expectDecodesTo(Dbc::load(kDbcPath), last, kFramesPerPose, p);
	auto health = Dbc::load(kDbcPath).decode(0x302, last[2].data, 8);
	EXPECT_GT(health.at("SinkDrops"), 0) << "drops reported in the health byte";
}

TEST(SocketCanSink, BusOffIsCountedAndRecovers)
{
	FakeCanIo io;
	hal::test::ManualClock clock;
	SocketCanSink sink(io, clock, CanSinkOptions{});
	ASSERT_TRUE(sink.open());
	io.errorFrames.push_back(CAN_ERR_BUSOFF);
	io.capacity = 0; // a bus-off controller takes nothing
	ASSERT_TRUE(sink.publish(samplePose()));
	EXPECT_EQ(sink.state(), CanSinkState::BusOff);
	EXPECT_EQ(sink.stats().busOff, 1u);
	io.errorFrames.push_back(CAN_ERR_RESTARTED);
	io.capacity = 1000;
	ASSERT_TRUE(sink.service());
	EXPECT_EQ(sink.state(), CanSinkState::Open);
	EXPECT_EQ(sink.stats().restarts, 1u);
	EXPECT_EQ(io.sent.size(), static_cast<size_t>(kFramesPerPose));
	io.errorFrames.push_back(CAN_ERR_CRTL);
	ASSERT_TRUE(sink.service());
	EXPECT_EQ(sink.stats().controllerErrors, 1u);
}

TEST(SocketCanSink, InterfaceDownReopensAfterTheInterval)
{
	FakeCanIo io;
	hal::test::ManualClock clock;
	CanSinkOptions opt;
	opt.reopenIntervalNs = 200'000'000;
	SocketCanSink sink(io, clock, opt);
	ASSERT_TRUE(sink.open());
	io.errnos.push_back(ENETDOWN);
	EXPECT_EQ(sink.publish(samplePose()).code(), -ENETDOWN);
	EXPECT_EQ(sink.state(), CanSinkState::Recovering);
	EXPECT_EQ(sink.stats().netDown, 1u);
	io.up = false;
	clock.advance(250'000'000);
	EXPECT_EQ(sink.publish(samplePose()).code(), -ENETDOWN) << "still down";
	EXPECT_EQ(sink.publish(samplePose()).code(), -ENETDOWN) << "no retry before the interval";
	EXPECT_EQ(io.opens, 2);
	io.up = true;
	clock.advance(250'000'000);
	ASSERT_TRUE(sink.service());
	EXPECT_EQ(sink.state(), CanSinkState::Open);
	EXPECT_EQ(sink.queued(), 0u);
	EXPECT_EQ(io.sent.size(), 3u * kFramesPerPose) << "queued poses survive the outage";
}

TEST(SocketCanSink, OpenFailsCleanly)
{
	FakeCanIo io;
	hal::test::ManualClock clock;
	CanSinkOptions opt;
	std::snprintf(opt.interface, sizeof(opt.interface), "can9");
	SocketCanSink sink(io, clock, opt);
	EXPECT_EQ(sink.open().code(), -ENODEV);
	EXPECT_EQ(sink.state(), CanSinkState::Closed);
}

TEST(SocketCanSink, RealSocketWithoutInterfaceIsAClearError)
{
	// This host has no CAN interface: the real seam must fail, not hang.
	SystemCanIo io;
	int fd = io.open("pirouette-nocan0");
	EXPECT_LT(fd, 0);
	if (fd >= 0)
		io.close(fd);
}

TEST(CandumpSink, LineFormat)
{
	CanFrame f;
	f.id = 0x123;
	f.len = 4;
	f.data[0] = 0xDE;
	f.data[1] = 0xAD;
	f.data[2] = 0xBE;
	f.data[3] = 0xEF;
	char buf[64];
	int n = CandumpSink::formatLine(buf, sizeof(buf), 1'700'000'000'123'456'789ll, "can0", f);
	EXPECT_STREQ(buf, "(1700000000.123456) can0 123#DEADBEEF");
	EXPECT_EQ(n, static_cast<int>(std::strlen(buf)));
}

TEST(CandumpSink, LogDecodesWithTheDbc)
{
	hal::test::ManualClock clock;
	char path[] = "/tmp/pirouette-candump-XXXXXX";
	int tmp = mkstemp(path);
	ASSERT_GE(tmp, 0);
	::close(tmp);
	hal::PoseMessage p = samplePose();
	{
		CandumpSink sink(clock);
		EXPECT_EQ(sink.publish(p).code(), -EBUSY);
		ASSERT_TRUE(sink.open(path));
		ASSERT_TRUE(sink.publish(p));
		p.frameSeq++;
		ASSERT_TRUE(sink.publish(p));
	}
	std::ifstream in(path);
	std::string line;
	std::vector<CanFrame> frames;
	const std::regex re(R"(^\((\d+)\.(\d{6})\) can0 ([0-9A-F]{3})#([0-9A-F]{16})$)");
	while (std::getline(in, line)) {
		std::smatch m;
		ASSERT_TRUE(std::regex_match(line, m, re)) << line;
		EXPECT_EQ(std::stoll(m[1]), p.publishNs / 1'000'000'000);
		CanFrame f;
		f.id = static_cast<uint32_t>(std::stoul(m[3], nullptr, 16));
		f.len = 8;
		for (int i = 0; i < 8; ++i)
			f.data[i] = static_cast<uint8_t>(std::stoul(m[4].str().substr(2 * i, 2), nullptr, 16));
		frames.push_back(f);
	}
	::unlink(path);
	ASSERT_EQ(frames.size(), 2u * kFramesPerPose);
	expectDecodesTo(Dbc::load(kDbcPath), frames.data() + kFramesPerPose, kFramesPerPose, p);
}

TEST(CandumpSink, CanUtilsParseTheLog)
{
	// can-utils' own parser (log2long) must read every line of our log.
	if (::access("/usr/bin/log2long", X_OK) != 0)
		GTEST_SKIP() << "can-utils (log2long) not installed";
	hal::test::ManualClock clock;
	char path[] = "/tmp/pirouette-candump-XXXXXX";
	int tmp = mkstemp(path);
	ASSERT_GE(tmp, 0);
	::close(tmp);
	{
		CandumpSink sink(clock);
		ASSERT_TRUE(sink.open(path));
		ASSERT_TRUE(sink.publish(samplePose()));
	}
	std::string cmd = std::string("/usr/bin/log2long < ") + path;
	FILE *p = ::popen(cmd.c_str(), "r");
	ASSERT_NE(p, nullptr);
	char line[256];
	int n = 0;
	bool sawHeader = false;
	while (std::fgets(line, sizeof(line), p)) {
		++n;
		if (std::strstr(line, " 300   [8]"))
			sawHeader = true;
	}
	EXPECT_EQ(::pclose(p), 0);
	::unlink(path);
	EXPECT_EQ(n, kFramesPerPose);
	EXPECT_TRUE(sawHeader);
}

TEST(CandumpSink, UnwritableFifoDropsInsteadOfBlocking)
{
	hal::test::ManualClock clock;
	int fds[2];
	ASSERT_EQ(pipe(fds), 0);
	ASSERT_EQ(fcntl(fds[1], F_SETFL, O_NONBLOCK), 0);
	CandumpSink sink(clock);
	sink.attach(fds[1]);
	hal::PoseMessage p = samplePose();
	int ok = 0, fail = 0;
	for (int i = 0; i < 200; ++i)
		(sink.publish(p) ? ok : fail)++;
	EXPECT_GT(ok, 0);
	EXPECT_GT(fail, 0) << "the pipe fills up";
	EXPECT_EQ(sink.droppedPoses(), static_cast<uint64_t>(fail));
	::close(fds[0]);
	::close(fds[1]);
}

} // namespace
} // namespace pirouette::socketcan
