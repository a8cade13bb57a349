// SPDX-License-Identifier: Apache-2.0
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lo/lo.h>
#include <lo/lo_lowlevel.h>

#include "pirouette/udp/osc_sink.h"

#include "manual_clock.h"

namespace pirouette::udp {
namespace {

// What liblo decoded: address -> (type tags, args as doubles / strings).
struct Decoded {
	std::string types;
	std::vector<double> num;
	std::vector<std::string> str;
};

int collect(const char *path, const char *types, lo_arg **argv, int argc, lo_message, void *user)
{
	auto *out = static_cast<std::multimap<std::string, Decoded> *>(user);
	Decoded d;
	d.types = types;
	// liblo packs arguments without 8-byte alignment: read them bytewise
	// (member access trips UBSan).
	for (int i = 0; i < argc; ++i) {
		const void *a = argv[i];
		switch (types[i]) {
		case 'i': {
			int32_t v;
			std::memcpy(&v, a, 4);
			d.num.push_back(v);
			break;
		}
		case 'h': {
			int64_t v;
			std::memcpy(&v, a, 8);
			d.num.push_back(static_cast<double>(v));
			break;
		}
		case 'f': {
			float v;
			std::memcpy(&v, a, 4);
			d.num.push_back(v);
			break;
		}
		case 's':
			d.str.push_back(static_cast<const char *>(a));
			break;
		default:
			ADD_FAILURE() << "unexpected type " << types[i];
		}
	}
	out->emplace(path, d);
	return 0;
}

// A UDP receiver on 127.0.0.1 (ephemeral port); liblo decodes the datagram
// through a unix-socket server so nothing but loopback is ever bound.
class LoopbackReceiver
{
public:
	LoopbackReceiver()
	{
		fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
		struct sockaddr_in sa;
		std::memset(&sa, 0, sizeof(sa));
		sa.sin_family = AF_INET;
		sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
		sa.sin_port = 0;
		ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr *>(&sa), sizeof(sa)) == 0;
		socklen_t len = sizeof(sa);
		ok_ = ok_ && ::getsockname(fd_, reinterpret_cast<sockaddr *>(&sa), &len) == 0;
		port_ = ntohs(sa.sin_port);
		std::snprintf(unixPath_, sizeof(unixPath_), "/tmp/pirouette-lo-%d", static_cast<int>(getpid()));
		server_ = lo_server_new_with_proto(unixPath_, LO_UNIX, nullptr);
		if (server_)
			lo_server_add_method(server_, nullptr, nullptr, collect, &messages);
	}
	~LoopbackReceiver()
	{
		if (server_)
			lo_server_free(server_);
		::unlink(unixPath_);
		if (fd_ >= 0)
			::close(fd_);
	}
	bool ok() const { return ok_ && server_; }
	uint16_t port() const { return port_; }
	// Receives one datagram (2 s bound) and lets liblo dispatch it.
	bool receive()
	{
		struct pollfd p = { fd_, POLLIN, 0 };
		if (::poll(&p, 1, 2000) != 1)
			return false;
		uint8_t buf[4096];
		ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
		if (n <= 0)
			return false;
		bytes = static_cast<size_t>(n);
		return lo_server_dispatch_data(server_, buf, bytes) > 0;
	}
	std::multimap<std::string, Decoded> messages;
	size_t bytes = 0;

private:
	int fd_ = -1;
	bool ok_ = false;
	uint16_t port_ = 0;
	char unixPath_[64] = {};
	lo_server server_ = nullptr;
};

hal::PoseMessage samplePose()
{
	hal::PoseMessage p;
	p.frameSeq = 123456789012ull;
	p.exposureMidNs = 9'876'543'210'123ll;
	p.publishNs = p.exposureMidNs + 21'000'000;
	p.status = hal::kPoseTracking;
	p.confidence = 0.75f;
	p.camerasUsed = 4;
	p.camerasTotal = 4;
	p.rootPositionMm[0] = 100.f;
	p.rootPositionMm[1] = 950.f;
	p.rootPositionMm[2] = -300.f;
	p.rootQuat[0] = 0.5f;
	p.rootQuat[1] = 0.5f;
	p.rootQuat[2] = -0.5f;
	p.rootQuat[3] = 0.5f;
	for (int i = 0; i < hal::PoseMessage::kJointAngles; ++i)
		p.jointAnglesRad[i] = 0.1f * static_cast<float>(i) - 0.9f;
	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j)
		for (int k = 0; k < 3; ++k)
			p.jointsMm[j][k] = static_cast<float>(j * 100 + k * 10);
	return p;
}

TEST(OscLiblo, NativeSchemaDecodes)
{
	LoopbackReceiver rx;
	ASSERT_TRUE(rx.ok()) << "cannot bind 127.0.0.1 / create the liblo server";
	SystemUdpIo io;
	hal::test::ManualClock clock;
	OscSinkOptions o;
	o.port = rx.port();
	OscSink sink(io, clock, o);
	ASSERT_TRUE(sink.open());
	hal::PoseMessage p = samplePose();
	ASSERT_TRUE(sink.publish(p));
	ASSERT_TRUE(rx.receive()) << "no datagram on loopback";
	std::printf("native bundle: %zu bytes, %zu messages\n", rx.bytes, rx.messages.size());
	auto &m = rx.messages;
	ASSERT_EQ(m.size(), 4u + hal::PoseMessage::kEvalJoints);

	const Decoded &frame = m.find("/pirouette/frame")->second;
	EXPECT_EQ(frame.types, "hhhi");
	EXPECT_EQ(frame.num[0], static_cast<double>(p.frameSeq));
	EXPECT_EQ(frame.num[1], static_cast<double>(p.exposureMidNs));
	EXPECT_EQ(frame.num[2], static_cast<double>(p.publishNs));
	EXPECT_EQ(frame.num[3], p.status);

	const Decoded &conf = m.find("/pirouette/confidence")->second;
	EXPECT_EQ(conf.types, "fii");
	EXPECT_FLOAT_EQ(conf.num[0], 0.75f);
	EXPECT_EQ(conf.num[1], 4);

	const Decoded &root = m.find("/pirouette/root")->second;
	ASSERT_EQ(root.types, "fffffff");
	for (int k = 0; k < 3; ++k)
		EXPECT_FLOAT_EQ(root.num[k], p.rootPositionMm[k]);
	for (int k = 0; k < 4; ++k)
		EXPECT_FLOAT_EQ(root.num[3 + k], p.rootQuat[k]);

	const Decoded &ang = m.find("/pirouette/angles")->second;
	ASSERT_EQ(ang.num.size(), static_cast<size_t>(hal::PoseMessage::kJointAngles));
	for (int i = 0; i < hal::PoseMessage::kJointAngles; ++i)
		EXPECT_FLOAT_EQ(ang.num[i], p.jointAnglesRad[i]);

	const Decoded &wrist = m.find("/pirouette/joint/r_wrist")->second;
	EXPECT_EQ(wrist.types, "fff");
	EXPECT_FLOAT_EQ(wrist.num[0], 800.f);
	EXPECT_FLOAT_EQ(wrist.num[2], 820.f);
}

// Bones as the firmware fills them (firmware/humanoid.h); arbitrary values
// here: this test checks the wire format, firmware_humanoid_vmc_test the
// geometry.
void addBones(hal::PoseMessage &p)
{
	for (int b = 0; b < hal::PoseMessage::kBones; ++b) {
		const float a = 0.1f * static_cast<float>(b + 1);
		p.boneQuat[b][0] = std::cos(a);
		p.boneQuat[b][1] = std::sin(a) * 0.6f;
		p.boneQuat[b][2] = std::sin(a) * 0.8f;
		p.boneQuat[b][3] = 0.f;
		p.boneOffsetMm[b][0] = 10.f * static_cast<float>(b);
		p.boneOffsetMm[b][1] = 100.f;
		p.boneOffsetMm[b][2] = -5.f;
	}
	p.bonesValid = 1;
}

TEST(OscLiblo, VmcSchemaDecodes)
{
	LoopbackReceiver rx;
	ASSERT_TRUE(rx.ok());
	SystemUdpIo io;
	hal::test::ManualClock clock;
	OscSinkOptions o;
	o.schema = OscSinkOptions::Schema::Vmc;
	o.port = rx.port();
	OscSink sink(io, clock, o);
	ASSERT_TRUE(sink.open());
	hal::PoseMessage p = samplePose();
	addBones(p);
	ASSERT_TRUE(sink.publish(p));
	ASSERT_TRUE(rx.receive());
	std::printf("VMC bundle: %zu bytes, %zu messages\n", rx.bytes, rx.messages.size());
	auto &m = rx.messages;
	const Decoded &ok = m.find("/VMC/Ext/OK")->second;
	ASSERT_EQ(ok.types, "iiii") << "v2.7: loaded, calibration state, calibration mode, tracking status";
	EXPECT_EQ(ok.num, (std::vector<double>{ 1, 3, 0, 1 }));
	EXPECT_NEAR(m.find("/VMC/Ext/T")->second.num[0], p.exposureMidNs * 1e-9, 1e-2);
	const Decoded &root = m.find("/VMC/Ext/Root/Pos")->second;
	ASSERT_EQ(root.types, "sfffffff");
	EXPECT_EQ(root.str[0], "root");
	EXPECT_EQ(root.num, (std::vector<double>{ 0, 0, 0, 0, 0, 0, 1 })) << "the avatar root is the rig origin";
	ASSERT_EQ(m.count("/VMC/Ext/Bone/Pos"), static_cast<size_t>(hal::PoseMessage::kBones));
	EXPECT_EQ(m.count("/VMC/Ext/Tra/Pos"), 0u);
	auto range = m.equal_range("/VMC/Ext/Bone/Pos");
	int seen = 0;
	for (auto it = range.first; it != range.second; ++it) {
		const Decoded &b = it->second;
		ASSERT_EQ(b.types, "sfffffff");
		int k = 0;
		while (k < hal::PoseMessage::kBones && b.str[0] != hal::kHumanoidBoneNames[k])
			++k;
		ASSERT_LT(k, hal::PoseMessage::kBones) << b.str[0];
		++seen;
		// Mirror X: position (-x, y, z) in metres, quaternion (x, -y, -z, w).
		EXPECT_FLOAT_EQ(b.num[0], -p.boneOffsetMm[k][0] * 0.001f) << b.str[0];
		EXPECT_FLOAT_EQ(b.num[1], 0.1f);
		EXPECT_FLOAT_EQ(b.num[2], -0.005f);
		EXPECT_FLOAT_EQ(b.num[3], p.boneQuat[k][1]);
		EXPECT_FLOAT_EQ(b.num[4], -p.boneQuat[k][2]);
		EXPECT_FLOAT_EQ(b.num[5], -p.boneQuat[k][3]);
		EXPECT_FLOAT_EQ(b.num[6], p.boneQuat[k][0]);
	}
	EXPECT_EQ(seen, hal::PoseMessage::kBones);
}

TEST(OscLiblo, NativeBonesGoInASecondBundle)
{
	LoopbackReceiver rx;
	ASSERT_TRUE(rx.ok());
	SystemUdpIo io;
	hal::test::ManualClock clock;
	OscSinkOptions o;
	o.port = rx.port();
	OscSink sink(io, clock, o);
	ASSERT_TRUE(sink.open());
	hal::PoseMessage p = samplePose();
	addBones(p);
	ASSERT_TRUE(sink.publish(p));
	ASSERT_TRUE(rx.receive());
	const size_t first = rx.bytes;
	ASSERT_TRUE(rx.receive()) << "the bone bundle";
	std::printf("native bundles: %zu + %zu bytes, %zu messages\n", first, rx.bytes, rx.messages.size());
	auto &m = rx.messages;
	ASSERT_EQ(m.size(), 4u + hal::PoseMessage::kEvalJoints + 1u + hal::PoseMessage::kBones);
	const Decoded &head = m.find("/pirouette/bones")->second;
	EXPECT_EQ(head.types, "hii") << "frame sequence, first bone, bone count";
	EXPECT_EQ(head.num[0], static_cast<double>(p.frameSeq));
	EXPECT_EQ(head.num[1], 0);
	EXPECT_EQ(head.num[2], hal::PoseMessage::kBones);
	for (int k = 0; k < hal::PoseMessage::kBones; ++k) {
		auto it = m.find(std::string("/pirouette/bone/") + hal::kHumanoidBoneNames[k]);
		ASSERT_NE(it, m.end()) << hal::kHumanoidBoneNames[k];
		ASSERT_EQ(it->second.types, "fffffff");
		for (int c = 0; c < 3; ++c)
			EXPECT_FLOAT_EQ(it->second.num[c], p.boneOffsetMm[k][c]) << "rig frame, mm";
		for (int c = 0; c < 4; ++c)
			EXPECT_FLOAT_EQ(it->second.num[3 + c], p.boneQuat[k][c]) << "rig frame, w x y z";
	}
	EXPECT_EQ(sink.stats().sent, 2u);
}

// The 1 Hz health record as the <root>/status bundle (the same record as
// MQTT's JSON and CAN's PIR_STATUS), decoded by liblo: the largest record
// (8 cameras with the longest names) fits one datagram.
TEST(OscLiblo, StatusBundleDecodes)
{
	LoopbackReceiver rx;
	ASSERT_TRUE(rx.ok()) << "cannot bind 127.0.0.1 / create the liblo server";
	SystemUdpIo io;
	hal::test::ManualClock clock;
	OscSinkOptions o;
	o.port = rx.port();
	OscSink sink(io, clock, o);
	ASSERT_TRUE(sink.open());
	hal::StatusRecord r;
	r.state = hal::BoxState::Degraded;
	r.uptimeS = 3600;
	r.frames = 107892;
	r.fps = 29.5f;
	r.deadlineMisses = 3;
	r.lostFrames = 17;
	r.stages[2] = { 4.1f, 6.2f };
	r.cameraCount = hal::StatusRecord::kMaxCameras;
	for (int i = 0; i < r.cameraCount; ++i) {
		std::memset(r.cameras[i].name, 'a' + i, sizeof(r.cameras[i].name) - 1);
		r.cameras[i].present = i != 1;
		r.cameras[i].delivered = 1000 + uint64_t(i);
		r.cameras[i].dropped = i == 1 ? 40 : 0;
	}
	r.cameras[1].device = hal::DeviceState::Reconnecting;
	r.cameras[1].reconnects = 2;
	r.canState = 4;
	r.modelSlot = 'B';
	r.modelVersion = 3;
	std::strcpy(r.modelId, "1e7f7f858a4ca028");
	r.modelCreatedS = 1797922196;
	r.signatureState = 1;
	r.modelState = 1;
	ASSERT_TRUE(sink.publishStatus(r));
	ASSERT_TRUE(rx.receive()) << "no datagram on loopback";
	std::printf("status bundle: %zu bytes, %zu messages\n", rx.bytes, rx.messages.size());
	EXPECT_LE(rx.bytes, kMaxDatagram);
	auto &m = rx.messages;
	ASSERT_EQ(m.count("/pirouette/status"), 1u);
	const Decoded &st = m.find("/pirouette/status")->second;
	EXPECT_EQ(st.types, "sihfi");
	EXPECT_EQ(st.str[0], "degraded");
	EXPECT_EQ(st.num[0], 3600);
	EXPECT_EQ(st.num[1], 107892);
	EXPECT_FLOAT_EQ(float(st.num[2]), 29.5f);
	EXPECT_EQ(st.num[3], 8);
	const Decoded &cnt = m.find("/pirouette/status/counters")->second;
	EXPECT_EQ(cnt.types, "hhhhhh");
	EXPECT_EQ(cnt.num[0], 3);
	EXPECT_EQ(cnt.num[3], 17);
	const Decoded &stages = m.find("/pirouette/status/stages")->second;
	EXPECT_EQ(stages.types.size(), 12u);
	EXPECT_FLOAT_EQ(float(stages.num[5]), 6.2f);
	ASSERT_EQ(m.count("/pirouette/status/camera"), 8u);
	bool sawMissing = false;
	for (auto it = m.lower_bound("/pirouette/status/camera"); it != m.upper_bound("/pirouette/status/camera");
	     ++it) {
		const Decoded &c = it->second;
		EXPECT_EQ(c.types, "issihhhh");
		EXPECT_EQ(c.str[0].size(), sizeof(r.cameras[0].name) - 1);
		if (c.num[0] == 1) {
			sawMissing = true;
			EXPECT_EQ(c.str[1], "reconnecting");
			EXPECT_EQ(c.num[1], 0) << "not present";
			EXPECT_EQ(c.num[3], 40) << "dropped";
			EXPECT_EQ(c.num[5], 2) << "reconnects";
		}
	}
	EXPECT_TRUE(sawMissing);
	const Decoded &dev = m.find("/pirouette/status/devices")->second;
	EXPECT_EQ(dev.str[0], "ok");
	EXPECT_EQ(dev.str[1], "down");
	const Decoded &model = m.find("/pirouette/status/model")->second;
	EXPECT_EQ(model.types, "sisssh");
	EXPECT_EQ(model.str[0], "B");
	EXPECT_EQ(model.str[1], "verified");
	EXPECT_EQ(model.str[2], "trial");
	EXPECT_EQ(model.str[3], std::string(r.modelId));
	ASSERT_EQ(model.num.size(), 2u);
	EXPECT_EQ(model.num[1], double(r.modelCreatedS));
	EXPECT_EQ(sink.statusSent(), 1u);
}

} // namespace
} // namespace pirouette::udp
