// SPDX-License-Identifier: Apache-2.0
// Body pose -> humanoid bones (firmware/humanoid) -> VMC bundle (hal/udp),
// read back with an OSC decoder written here from the OSC 1.0 spec (it
// shares no code with OscWriter), then rebuilt into joint positions by a
// forward kinematics written here in Unity's frame over the Unity bone
// hierarchy, and compared with body::forwardKinematics of the same pose.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/body/body_model.h"
#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/udp/osc_sink.h"

#include "humanoid.h"

namespace pirouette::firmware {
namespace {

// ---- OSC 1.0 decoder (independent of hal/udp) -------------------------------

struct OscMessage {
	std::string address;
	std::string types; // without the comma
	std::vector<double> num;
	std::vector<std::string> str;
};

class OscReader
{
public:
	OscReader(const uint8_t *p, size_t n) : p_(p), n_(n) {}
	// Parses one packet (bundle or message), recursing into nested bundles.
	bool packet(size_t begin, size_t end, std::vector<OscMessage> &out)
	{
		if (end - begin >= 8 && std::memcmp(p_ + begin, "#bundle\0", 8) == 0) {
			size_t at = begin + 16; // "#bundle\0" + 8-byte timetag
			while (at < end) {
				if (at + 4 > end)
					return false;
				const uint32_t size = u32(at);
				at += 4;
				if (size % 4 != 0 || at + size > end || !packet(at, at + size, out))
					return false;
				at += size;
			}
			return at == end;
		}
		OscMessage m;
		size_t at = begin;
		if (!string(at, end, m.address) || m.address.empty() || m.address[0] != '/')
			return false;
		std::string tags;
		if (!string(at, end, tags) || tags.empty() || tags[0] != ',')
			return false;
		m.types = tags.substr(1);
		for (char t : m.types) {
			switch (t) {
			case 'i':
				if (at + 4 > end)
					return false;
				m.num.push_back(double(int32_t(u32(at))));
				at += 4;
				break;
			case 'f': {
				if (at + 4 > end)
					return false;
				const uint32_t u = u32(at);
				float f;
				std::memcpy(&f, &u, 4);
				m.num.push_back(f);
				at += 4;
				break;
			}
			case 'h':
				if (at + 8 > end)
					return false;
				m.num.push_back(double(int64_t((uint64_t(u32(at)) << 32) | u32(at + 4))));
				at += 8;
				break;
			case 's': {
				std::string s;
				if (!string(at, end, s))
					return false;
				m.str.push_back(s);
				break;
			}
			default:
				return false;
			}
		}
		if (at != end)
			return false;
		out.push_back(m);
		return true;
	}

private:
	uint32_t u32(size_t at) const
	{
		return (uint32_t(p_[at]) << 24) | (uint32_t(p_[at + 1]) << 16) | (uint32_t(p_[at + 2]) << 8) |
		       uint32_t(p_[at + 3]);
	}
	// OSC-string: ASCII, NUL-terminated, zero-padded to a multiple of 4.
	bool string(size_t &at, size_t end, std::string &s) const
	{
		size_t z = at;
		while (z < end && p_[z] != 0)
			++z;
		if (z >= end)
			return false;
		s.assign(reinterpret_cast<const char *>(p_ + at), z - at);
		size_t next = at + (s.size() / 4 + 1) * 4;
		if (next > end)
			return false;
		for (size_t k = z; k < next; ++k)
			if (p_[k] != 0)
				return false;
		at = next;
		return true;
	}
	const uint8_t *p_;
	size_t n_;
};

// The encoder without a socket.
struct NullIo : udp::UdpIo {
	int open(const SocketOptions &) override { return 3; }
	int close(int) override { return 0; }
	int sendTo(int, const void *, size_t s, const Endpoint &) override { return int(s); }
};
struct FixedClock : hal::Clock {
	int64_t nowNs() const override { return 0; }
	void sleepUntilNs(int64_t) override {}
};

// ---- Unity-side forward kinematics ------------------------------------------

using V3 = Eigen::Vector3d;
using Q = Eigen::Quaterniond;

// The Unity humanoid hierarchy of the bones sent (HumanBodyBones; a real
// avatar may have Shoulder / UpperChest bones in between, identity here).
const std::map<std::string, std::string> kParent = {
	{ "Hips", "" },
	{ "Spine", "Hips" },
	{ "Chest", "Spine" },
	{ "Neck", "Chest" },
	{ "Head", "Neck" },
	{ "LeftUpperArm", "Chest" },
	{ "LeftLowerArm", "LeftUpperArm" },
	{ "LeftHand", "LeftLowerArm" },
	{ "RightUpperArm", "Chest" },
	{ "RightLowerArm", "RightUpperArm" },
	{ "RightHand", "RightLowerArm" },
	{ "LeftUpperLeg", "Hips" },
	{ "LeftLowerLeg", "LeftUpperLeg" },
	{ "LeftFoot", "LeftLowerLeg" },
	{ "RightUpperLeg", "Hips" },
	{ "RightLowerLeg", "RightUpperLeg" },
	{ "RightFoot", "RightLowerLeg" },
};

// Rig (right-handed, mm) <-> Unity (left-handed, x right, y up, z forward, m).
// The body faces +Z with its left at +X; a Unity avatar faces +Z with its
// right at +X: the conversion mirrors X.
V3 toUnity(const V3 &rigMm) { return V3(-rigMm.x(), rigMm.y(), rigMm.z()) * 1e-3; }
V3 toRig(const V3 &unityM) { return V3(-unityM.x(), unityM.y(), unityM.z()) * 1e3; }

struct Decoded {
	bool ok = false;
	std::vector<double> okArgs;
	std::string okTypes;
	double t = 0;
	V3 rootPos = V3::Zero();
	Q rootRot = Q::Identity();
	std::map<std::string, std::pair<V3, Q>> local; // Unity local position (m), rotation
	std::map<std::string, std::pair<V3, Q>> world; // composed over kParent
};

Decoded decodeVmc(const uint8_t *buf, size_t n)
{
	Decoded d;
	std::vector<OscMessage> msgs;
	OscReader r(buf, n);
	if (!r.packet(0, n, msgs))
		return d;
	int roots = 0;
	for (const OscMessage &m : msgs) {
		if (m.address == "/VMC/Ext/OK") {
			d.okTypes = m.types;
			d.okArgs = m.num;
		} else if (m.address == "/VMC/Ext/T") {
			d.t = m.num.at(0);
		} else if (m.address == "/VMC/Ext/Root/Pos" || m.address == "/VMC/Ext/Bone/Pos") {
			if (m.types != "sfffffff")
				return d;
			const V3 p(m.num[0], m.num[1], m.num[2]);
			const Q q(m.num[6], m.num[3], m.num[4], m.num[5]); // sent x y z w
			if (m.address == "/VMC/Ext/Root/Pos") {
				if (m.str[0] != "root")
					return d;
				d.rootPos = p, d.rootRot = q, ++roots;
			} else {
				if (!kParent.count(m.str[0]) || d.local.count(m.str[0]))
					return d; // unknown or repeated bone
				d.local[m.str[0]] = { p, q };
			}
		} else {
			return d; // unexpected address
		}
	}
	if (roots != 1)
		return d;
	// World transforms: parents first (the map is not in hierarchy order).
	std::function<std::pair<V3, Q>(const std::string &)> world = [&](const std::string &b) {
		if (auto it = d.world.find(b); it != d.world.end())
			return it->second;
		const auto &[lp, lq] = d.local.at(b);
		const std::string &parent = kParent.at(b);
		std::pair<V3, Q> pw = parent.empty() ? std::make_pair(d.rootPos, d.rootRot) : world(parent);
		std::pair<V3, Q> w{ pw.first + pw.second * lp, pw.second * lq };
		d.world[b] = w;
		return w;
	};
	for (const auto &[name, _] : d.local)
		world(name);
	d.ok = true;
	return d;
}

// Eval joints rebuilt from the received rotations and the body's own offsets
// (not the offsets the message carries), back in the rig frame, mm.
std::array<V3, body::kNumEvalJoints> rebuildJoints(const Decoded &d, const body::BodyModel &m)
{
	using namespace body;
	auto R = [&](const char *b) {
		return d.world.at(b).second;
	};
	std::array<V3, kNumSegments> o; // segment origins, Unity m
	std::array<Q, kNumSegments> r;
	o[Pelvis] = d.world.at("Hips").first;
	r[Pelvis] = R("Hips");
	o[Torso] = o[Pelvis] + r[Pelvis] * toUnity(m.offset[Torso]);
	r[Torso] = R("Chest"); // the rigid torso carries neck and arms
	o[Head] = o[Torso] + r[Torso] * toUnity(m.offset[Head]);
	r[Head] = R("Head");
	struct Limb {
		int seg, parentSeg;
		const char *bone;
	};
	const Limb limbs[] = {
		{ LUpperArm, Torso, "LeftUpperArm" },
		{ LForearm, LUpperArm, "LeftLowerArm" },
		{ LHand, LForearm, "LeftHand" },
		{ RUpperArm, Torso, "RightUpperArm" },
		{ RForearm, RUpperArm, "RightLowerArm" },
		{ RHand, RForearm, "RightHand" },
		{ LThigh, Pelvis, "LeftUpperLeg" },
		{ LShin, LThigh, "LeftLowerLeg" },
		{ LFoot, LShin, "LeftFoot" },
		{ RThigh, Pelvis, "RightUpperLeg" },
		{ RShin, RThigh, "RightLowerLeg" },
		{ RFoot, RShin, "RightFoot" },
	};
	for (const Limb &l : limbs) {
		o[l.seg] = o[l.parentSeg] + r[l.parentSeg] * toUnity(m.offset[l.seg]);
		r[l.seg] = R(l.bone);
	}
	std::array<V3, kNumEvalJoints> j;
	for (int k = 0; k < kNumEvalJoints; ++k) {
		const int s = kEvalJointSegment[k];
		j[k] = toRig(o[s] + r[s] * toUnity(m.jointOffset[k]));
	}
	return j;
}

// A subject that is not the default one (offsets must come from the model).
body::BodyModel subject()
{
	body::BodyModel m = body::defaultBodyModel();
	for (int s = 0; s < body::kNumSegments; ++s)
		m.offset[s] *= 0.9 + 0.013 * s;
	m.offset[body::LThigh].z() += 15;
	m.jointOffset[body::JHead] = body::Vec3<double>(5, 240, 20);
	return m;
}

body::Pose<double> randomPose(std::mt19937 &rng)
{
	std::uniform_real_distribution<double> u(0, 1);
	body::Pose<double> p;
	for (int d = 0; d < body::kNumDof; ++d)
		p.theta[d] = body::kDofs[d].minRad + u(rng) * (body::kDofs[d].maxRad - body::kDofs[d].minRad);
	p.root = Q(u(rng) - .5, u(rng) - .5, u(rng) - .5, u(rng) - .5).normalized();
	p.rootPos = V3(4000 * u(rng) - 2000, 700 + 500 * u(rng), 4000 * u(rng) - 2000);
	return p;
}

struct Result {
	double maxJointMm = 0;      // rebuilt from rotations + body offsets
	double maxBoneOriginMm = 0; // bone positions from the sent offsets
};

// One pose through the whole path; accumulates the worst errors.
void roundTrip(const body::BodyModel &model, const body::Pose<double> &pose, Result &res, size_t *bytes = nullptr)
{
	const body::BodyModelF mf = model.cast<float>();
	const body::Pose<float> pf = pose.cast<float>();
	hal::PoseMessage msg;
	msg.status = hal::kPoseTracking;
	fillHumanoid(mf, pf, msg);

	NullIo io;
	FixedClock clock;
	udp::OscSinkOptions o;
	o.schema = udp::OscSinkOptions::Schema::Vmc;
	udp::OscSink sink(io, clock, o);
	uint8_t buf[udp::kMaxDatagram];
	const size_t n = sink.encode(msg, buf, sizeof(buf));
	ASSERT_GT(n, 0u);
	if (bytes)
		*bytes = n;
	const Decoded d = decodeVmc(buf, n);
	ASSERT_TRUE(d.ok) << "the bundle does not decode as OSC 1.0 / VMC";
	ASSERT_EQ(d.local.size(), kParent.size()) << "one Bone/Pos per humanoid bone";

	body::FkResult<double> fk;
	body::forwardKinematics(model, pose, fk);
	const auto joints = rebuildJoints(d, model);
	for (int j = 0; j < body::kNumEvalJoints; ++j)
		res.maxJointMm = std::max(res.maxJointMm, (joints[j] - fk.joints[j]).norm());

	// Sent local positions: the bones sit where the segments start.
	const std::pair<const char *, int> origins[] = {
		{ "Hips", body::Pelvis },
		{ "Spine", body::Torso },
		{ "Neck", body::Head },
		{ "LeftUpperArm", body::LUpperArm },
		{ "LeftLowerArm", body::LForearm },
		{ "LeftHand", body::LHand },
		{ "RightUpperArm", body::RUpperArm },
		{ "RightLowerArm", body::RForearm },
		{ "RightHand", body::RHand },
		{ "LeftUpperLeg", body::LThigh },
		{ "LeftLowerLeg", body::LShin },
		{ "LeftFoot", body::LFoot },
		{ "RightUpperLeg", body::RThigh },
		{ "RightLowerLeg", body::RShin },
		{ "RightFoot", body::RFoot },
	};
	for (const auto &[bone, seg] : origins)
		res.maxBoneOriginMm =
			std::max(res.maxBoneOriginMm, (toRig(d.world.at(bone).first) - fk.bones[seg].origin).norm());
}

TEST(HumanoidVmc, RandomPosesRebuildWithinAMillimetre)
{
	std::mt19937 rng(19);
	const body::BodyModel model = subject();
	Result res;
	size_t bytes = 0;
	for (int i = 0; i < 1000; ++i)
		roundTrip(model, randomPose(rng), res, &bytes);
	std::printf("1000 random poses: joints rebuilt from Bone/Pos rotations max %.4f mm, bone origins from the "
		    "sent offsets max %.4f mm; VMC bundle %zu bytes\n",
		    res.maxJointMm, res.maxBoneOriginMm, bytes);
	EXPECT_LT(res.maxJointMm, 1.0);
	EXPECT_LT(res.maxBoneOriginMm, 1.0);
	EXPECT_LE(bytes, udp::kMaxDatagram);
}

std::string readFile(const std::string &path)
{
	std::string text;
	if (FILE *f = std::fopen(path.c_str(), "rb")) {
		char buf[65536];
		size_t n;
		while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0)
			text.append(buf, n);
		std::fclose(f);
	}
	return text;
}

TEST(HumanoidVmc, DanceClipRebuildsWithinAMillimetre)
{
	// The first 300 frames (10 s) of 05_02: retargeting the whole clip takes
	// most of a minute under ASan.
	const std::string dir = std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/clips/";
	const std::string asf = readFile(dir + "05.asf");
	std::string amc = readFile(dir + "05_02.amc");
	const size_t cut = amc.find("\n301\n");
	ASSERT_NE(cut, std::string::npos);
	amc.resize(cut + 1);
	const mocap::Retargeted rt = mocap::retarget(mocap::parseAsfAmc(asf, "05.asf", amc, "05_02.amc"));
	ASSERT_EQ(rt.poses.size(), 300u);
	Result res;
	for (const body::Pose<double> &p : rt.poses)
		roundTrip(rt.model, p, res);
	std::printf("05_02 (first %zu frames): joints rebuilt max %.4f mm, bone origins max %.4f mm\n", rt.poses.size(),
		    res.maxJointMm, res.maxBoneOriginMm);
	EXPECT_LT(res.maxJointMm, 1.0);
	EXPECT_LT(res.maxBoneOriginMm, 1.0);
}

// Chirality: the receiving avatar is a body, not its mirror image, whatever
// the world mapping. In Unity's left-handed frame right = up x forward.
TEST(HumanoidVmc, AvatarIsNotMirrored)
{
	const body::BodyModel model = body::defaultBodyModel();
	std::mt19937 rng(7);
	for (int i = 0; i < 50; ++i) {
		body::Pose<double> pose; // T-pose, random heading and tilt
		pose.root = randomPose(rng).root;
		pose.rootPos = V3(0, 950, 0);
		hal::PoseMessage msg;
		fillHumanoid(model.cast<float>(), pose.cast<float>(), msg);
		NullIo io;
		FixedClock clock;
		udp::OscSinkOptions o;
		o.schema = udp::OscSinkOptions::Schema::Vmc;
		uint8_t buf[udp::kMaxDatagram];
		const size_t n = udp::OscSink(io, clock, o).encode(msg, buf, sizeof(buf));
		const Decoded d = decodeVmc(buf, n);
		ASSERT_TRUE(d.ok);
		const Q hips = d.world.at("Hips").second;
		const V3 forward = hips * V3(0, 0, 1), up = hips * V3(0, 1, 0);
		const V3 right = up.cross(forward); // Unity: Vector3.Cross(up, forward)
		const V3 lr = d.world.at("RightHand").first - d.world.at("LeftHand").first;
		EXPECT_GT(lr.dot(right), 1.0) << "right hand on the avatar's right (arm span > 1 m)";
		if (i == 0) {
			// Identity root: the T-pose is Unity's rest pose, every local
			// rotation identity, facing +Z with the right hand at +X.
			body::Pose<double> rest;
			hal::PoseMessage r;
			fillHumanoid(model.cast<float>(), rest.cast<float>(), r);
			const size_t m = udp::OscSink(io, clock, o).encode(r, buf, sizeof(buf));
			const Decoded dr = decodeVmc(buf, m);
			ASSERT_TRUE(dr.ok);
			for (const auto &[name, t] : dr.local)
				EXPECT_NEAR(std::abs(t.second.w()), 1.0, 1e-6) << name;
			EXPECT_GT(dr.world.at("RightHand").first.x(), 0.5);
			EXPECT_LT(dr.world.at("LeftHand").first.x(), -0.5);
			EXPECT_GT(dr.world.at("LeftFoot").first.z(), dr.world.at("LeftLowerLeg").first.z() - 1e-6);
		}
	}
}

TEST(HumanoidVmc, OkCarriesLoadedCalibrationAndTracking)
{
	NullIo io;
	FixedClock clock;
	udp::OscSinkOptions o;
	o.schema = udp::OscSinkOptions::Schema::Vmc;
	udp::OscSink sink(io, clock, o);
	uint8_t buf[udp::kMaxDatagram];
	auto okOf = [&](const hal::PoseMessage &m) {
		const size_t n = sink.encode(m, buf, sizeof(buf));
		std::vector<OscMessage> msgs;
		EXPECT_TRUE(OscReader(buf, n).packet(0, n, msgs));
		for (const OscMessage &x : msgs)
			if (x.address == "/VMC/Ext/OK") {
				EXPECT_EQ(x.types, "iiii");
				return x.num;
			}
		return std::vector<double>{};
	};
	hal::PoseMessage m;
	m.status = hal::kPoseLearningBackground;
	EXPECT_EQ(okOf(m), (std::vector<double>{ 0, 2, 0, 0 })) << "no bones yet, calibrating, not tracking";
	fillHumanoid(body::defaultBodyModel().cast<float>(), body::Pose<float>{}, m);
	m.status = hal::kPoseTracking;
	EXPECT_EQ(okOf(m), (std::vector<double>{ 1, 3, 0, 1 }));
	m.status = hal::kPoseLost;
	EXPECT_EQ(okOf(m), (std::vector<double>{ 1, 3, 0, 0 }));
}

// Frame-loop path: the conversion and both encoders allocate nothing.
TEST(HumanoidVmc, FillAndEncodeDoNotAllocate)
{
	const body::BodyModelF model = subject().cast<float>();
	std::mt19937 rng(5);
	std::vector<body::Pose<float>> poses;
	for (int i = 0; i < 100; ++i)
		poses.push_back(randomPose(rng).cast<float>());
	NullIo io;
	FixedClock clock;
	udp::OscSinkOptions vo;
	vo.schema = udp::OscSinkOptions::Schema::Vmc;
	udp::OscSink vmc(io, clock, vo), native(io, clock, udp::OscSinkOptions{});
	ASSERT_TRUE(vmc.open());
	ASSERT_TRUE(native.open());
	hal::PoseMessage msg;
	size_t bytes = 0;
	common::tripwire::reset();
	{
		common::tripwire::Scope armed;
		for (int i = 0; i < 10000; ++i) {
			fillHumanoid(model, poses[size_t(i % 100)], msg);
			bytes += vmc.publish(msg) ? vmc.stats().lastBytes : 0;
			bytes += native.publish(msg) ? native.stats().lastBytes : 0;
		}
	}
	EXPECT_EQ(common::tripwire::allocations(), 0u);
	EXPECT_EQ(vmc.stats().sent, 10000u);
	EXPECT_EQ(native.stats().sent, 20000u);
	EXPECT_GT(bytes, 0u);
}

} // namespace
} // namespace pirouette::firmware
