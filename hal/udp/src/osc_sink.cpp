// SPDX-License-Identifier: Apache-2.0
#include "pirouette/udp/osc_sink.h"

#include <arpa/inet.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "pirouette/common/log.h"

namespace pirouette::udp {

const char *const kOscJointNames[hal::PoseMessage::kEvalJoints] = {
	"pelvis",  "thorax", "head",  "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist",
	"r_wrist", "l_hip",  "r_hip", "l_knee",     "r_knee",     "l_ankle", "r_ankle",
};

OscSink::OscSink(UdpIo &io, hal::Clock &clock, const OscSinkOptions &options)
	: io_(io), clock_(clock), options_(options)
{
	options_.host[sizeof(options_.host) - 1] = '\0';
	options_.multicastInterface[sizeof(options_.multicastInterface) - 1] = '\0';
	options_.root[sizeof(options_.root) - 1] = '\0';
	// As few bone bundles as fit one datagram each (one with the default
	// root, two with a long one).
	hal::PoseMessage probe;
	probe.bonesValid = 1;
	for (boneBundles_ = 1; boneBundles_ < hal::PoseMessage::kBones; ++boneBundles_) {
		bool fits = true;
		for (int part = 1; part < datagrams(probe); ++part)
			fits = fits && encode(probe, part, buf_, sizeof(buf_)) > 0;
		if (fits)
			break;
	}
}

OscSink::~OscSink() { close(); }

Status OscSink::open()
{
	if (fd_ >= 0)
		return Status::error(-EBUSY, "osc: already open");
	uint32_t addr = 0;
	const char *why = nullptr;
	// Resolved here, once: publish() never does DNS. The caller reports the
	// failure (with the host), so nothing is logged here.
	if (!resolveIpv4(options_.host, addr, &why))
		return Status::error(-EHOSTUNREACH, why);
	if (options_.port == 0)
		return Status::error(-EINVAL, "osc: destination port 0");
	if (options_.root[0] != '/')
		return Status::error(-EINVAL, "osc: address root must start with '/'");
	// OSC 1.0 address characters: printable ASCII without space and the
	// pattern characters # * , ? [ ] { } (found by fuzz_osc_encoder: a
	// non-ASCII root was sent as is).
	for (const char *c = options_.root; *c; ++c)
		if (*c < 0x21 || *c > 0x7e || std::strchr("#*,?[]{}", *c))
			return Status::error(
				-EINVAL, "osc: address root: only printable ASCII without space or # * , ? [ ] { }");
	{
		// Every bundle has a fixed layout; the longest root must still fit
		// one datagram with all bones.
		hal::PoseMessage probe;
		probe.bonesValid = 1;
		for (int part = 0; part < datagrams(probe); ++part)
			if (encode(probe, part, buf_, sizeof(buf_)) == 0)
				return Status::error(
					-EMSGSIZE,
					"osc: address root too long: the bone bundle would not fit one datagram");
	}
	UdpIo::SocketOptions so;
	uint8_t first = static_cast<uint8_t>(addr & 0xff); // network order: first octet in the low byte
	so.multicast = first >= 224 && first <= 239;
	so.ttl = options_.multicastTtl;
	so.loop = options_.multicastLoop;
	if (options_.multicastInterface[0] && !parseIpv4(options_.multicastInterface, so.interfaceBe))
		return Status::error(-EINVAL, "osc: multicast interface is not an IPv4 address");
	int fd = io_.open(so);
	if (fd < 0)
		return Status::error(fd, "osc: cannot create the UDP socket");
	fd_ = fd;
	to_.addrBe = addr;
	to_.port = options_.port;
	char dotted[INET_ADDRSTRLEN] = "";
	struct in_addr ia;
	ia.s_addr = addr;
	inet_ntop(AF_INET, &ia, dotted, sizeof(dotted));
	PLOG(Udp, Info, "osc: sending %s poses to %s (%s):%u (%s)",
	     options_.schema == OscSinkOptions::Schema::Vmc ? "VMC" : "pirouette", options_.host, dotted,
	     static_cast<unsigned>(options_.port), so.multicast ? "multicast" : "unicast");
	return Status::ok();
}

void OscSink::close()
{
	if (fd_ >= 0)
		io_.close(fd_);
	fd_ = -1;
}

void OscSink::encodeNative(const hal::PoseMessage &p, OscWriter &w) const
{
	char addr[64];
	const char *root = options_.root;
	w.beginBundle();

	std::snprintf(addr, sizeof(addr), "%s/frame", root);
	w.beginMessage(addr, "hhhi");
	w.h(static_cast<int64_t>(p.frameSeq));
	w.h(p.exposureMidNs);
	w.h(p.publishNs);
	w.i(static_cast<int32_t>(p.status));
	w.endMessage();

	std::snprintf(addr, sizeof(addr), "%s/confidence", root);
	w.beginMessage(addr, "fii");
	w.f(p.confidence);
	w.i(p.camerasUsed);
	w.i(p.camerasTotal);
	w.endMessage();

	std::snprintf(addr, sizeof(addr), "%s/root", root);
	w.beginMessage(addr, "fffffff");
	for (float v : p.rootPositionMm)
		w.f(v);
	for (float v : p.rootQuat)
		w.f(v);
	w.endMessage();

	char tags[hal::PoseMessage::kJointAngles + 1];
	std::memset(tags, 'f', hal::PoseMessage::kJointAngles);
	tags[hal::PoseMessage::kJointAngles] = '\0';
	std::snprintf(addr, sizeof(addr), "%s/angles", root);
	w.beginMessage(addr, tags);
	for (float v : p.jointAnglesRad)
		w.f(v);
	w.endMessage();

	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j) {
		std::snprintf(addr, sizeof(addr), "%s/joint/%s", root, kOscJointNames[j]);
		w.beginMessage(addr, "fff");
		for (float v : p.jointsMm[j])
			w.f(v);
		w.endMessage();
	}
}

void OscSink::encodeNativeBones(const hal::PoseMessage &p, int bundle, OscWriter &w) const
{
	char addr[96];
	const char *root = options_.root;
	const int per = (hal::PoseMessage::kBones + boneBundles_ - 1) / boneBundles_;
	const int first = bundle * per;
	const int end = first + per < hal::PoseMessage::kBones ? first + per : hal::PoseMessage::kBones;
	w.beginBundle();
	std::snprintf(addr, sizeof(addr), "%s/bones", root);
	w.beginMessage(addr, "hii");
	w.h(static_cast<int64_t>(p.frameSeq));
	w.i(first);
	w.i(end - first);
	w.endMessage();
	for (int b = first; b < end; ++b) {
		std::snprintf(addr, sizeof(addr), "%s/bone/%s", root, hal::kHumanoidBoneNames[b]);
		w.beginMessage(addr, "fffffff");
		for (float v : p.boneOffsetMm[b])
			w.f(v);
		for (float v : p.boneQuat[b])
			w.f(v);
		w.endMessage();
	}
}

void OscSink::encodeVmc(const hal::PoseMessage &p, OscWriter &w) const
{
	// VMC speaks Unity: left-handed, x right, y up, z forward, metres,
	// quaternions x y z w. Mirroring X maps the rig's right-handed Y-up frame
	// and the body's rest frame (facing +Z, left at +X) onto Unity's avatar
	// rest frame (facing +Z, right at +X): p -> (-x, y, z),
	// q(w, x, y, z) -> (w, x, -y, -z). Applied to world and bone-local
	// vectors alike, so a T-pose is identity everywhere.
	auto pos = [&](const float *mm) {
		w.f(-mm[0] * 0.001f);
		w.f(mm[1] * 0.001f);
		w.f(mm[2] * 0.001f);
	};
	auto quat = [&](const float *q) {
		w.f(q[1]);
		w.f(-q[2]);
		w.f(-q[3]);
		w.f(q[0]);
	};
	const bool bones = p.bonesValid != 0;
	w.beginBundle();
	// v2.7: loaded (bones follow), calibration state, calibration mode,
	// tracking status.
	w.beginMessage("/VMC/Ext/OK", "iiii");
	w.i(bones ? 1 : 0);
	w.i(p.status & hal::kPoseLearningBackground ? kVmcCalibrating : kVmcCalibrated);
	w.i(0); // normal calibration mode (not MR)
	w.i(p.status & hal::kPoseTracking ? 1 : 0);
	w.endMessage();
	w.beginMessage("/VMC/Ext/T", "f");
	w.f(static_cast<float>(static_cast<double>(p.exposureMidNs) * 1e-9));
	w.endMessage();
	// The avatar root is the rig's world origin; the pelvis pose travels in
	// the Hips bone (local to the root).
	static const float zero[3] = {};
	static const float identity[4] = { 1.f, 0.f, 0.f, 0.f };
	w.beginMessage("/VMC/Ext/Root/Pos", "sfffffff");
	w.s("root");
	pos(zero);
	quat(identity);
	w.endMessage();
	if (!bones)
		return;
	for (int b = 0; b < hal::PoseMessage::kBones; ++b) {
		w.beginMessage("/VMC/Ext/Bone/Pos", "sfffffff");
		w.s(hal::kHumanoidBoneNames[b]);
		pos(p.boneOffsetMm[b]);
		quat(p.boneQuat[b]);
		w.endMessage();
	}
}

int OscSink::datagrams(const hal::PoseMessage &pose) const
{
	return options_.schema == OscSinkOptions::Schema::Pirouette && pose.bonesValid ? 1 + boneBundles_ : 1;
}

size_t OscSink::encode(const hal::PoseMessage &pose, int part, uint8_t *buf, size_t capacity) const
{
	OscWriter w(buf, capacity);
	if (part < 0 || part >= datagrams(pose))
		return 0;
	if (options_.schema == OscSinkOptions::Schema::Vmc)
		encodeVmc(pose, w);
	else if (part == 0)
		encodeNative(pose, w);
	else
		encodeNativeBones(pose, part - 1, w);
	return w.ok() ? w.size() : 0;
}

Status OscSink::publish(const hal::PoseMessage &pose)
{
	if (fd_ < 0)
		return Status::error(-EBUSY, "osc: publish() needs an open sink");
	hal::PoseMessage m = pose;
	if (m.publishNs == 0)
		m.publishNs = clock_.nowNs();
	const int parts = datagrams(m);
	for (int part = 0; part < parts; ++part) {
		size_t n = encode(m, part, buf_, sizeof(buf_));
		if (n == 0)
			return Status::error(-EMSGSIZE, "osc: bundle larger than one datagram");
		stats_.lastBytes = n;
		int r = io_.sendTo(fd_, buf_, n, to_);
		if (r >= 0) {
			++stats_.sent;
			continue;
		}
		if (r == -EAGAIN || r == -ENOBUFS) {
			++stats_.dropped;
			return Status::ok(); // dropping is the documented behaviour, not an error
		}
		++stats_.errors;
		PLOG(Udp, Debug, "osc: send failed: %s", std::strerror(-r));
		return Status::error(r, "osc: send failed");
	}
	return Status::ok();
}

size_t OscSink::encodeStatus(const hal::StatusRecord &r, uint8_t *buf, size_t capacity) const
{
	OscWriter w(buf, capacity);
	char addr[96];
	const char *root = options_.root;
	auto at = [&](const char *leaf) {
		std::snprintf(addr, sizeof(addr), "%s/status%s", root, leaf);
		return addr;
	};
	w.beginBundle();
	w.beginMessage(at(""), "sihfi");
	w.s(hal::boxStateName(r.state));
	w.i(int32_t(r.uptimeS > 0x7fffffff ? 0x7fffffff : r.uptimeS));
	w.h(int64_t(r.frames));
	w.f(r.fps);
	w.i(r.cameraCount);
	w.endMessage();
	w.beginMessage(at("/counters"), "hhhhhh");
	w.h(int64_t(r.deadlineMisses));
	w.h(int64_t(r.skippedTriggerSlots));
	w.h(int64_t(r.droppedSets));
	w.h(int64_t(r.lostFrames));
	w.h(int64_t(r.sinkErrors));
	w.h(int64_t(r.canDrops));
	w.endMessage();
	w.beginMessage(at("/stages"), "ffffffffffff");
	for (const hal::StageHealth &st : r.stages) {
		w.f(st.p50Ms);
		w.f(st.p99Ms);
	}
	w.endMessage();
	const int cams =
		r.cameraCount > hal::StatusRecord::kMaxCameras ? hal::StatusRecord::kMaxCameras : r.cameraCount;
	for (int i = 0; i < cams; ++i) {
		const hal::CameraHealth &c = r.cameras[i];
		char name[sizeof(c.name) + 1];
		std::snprintf(name, sizeof(name), "%s", c.name);
		w.beginMessage(at("/camera"), "issihhhh");
		w.i(i);
		w.s(name);
		w.s(hal::deviceStateName(c.device));
		w.i(c.present ? 1 : 0);
		w.h(int64_t(c.delivered));
		w.h(int64_t(c.dropped));
		w.h(int64_t(c.late));
		w.h(int64_t(c.reconnects));
		w.endMessage();
	}
	static const char *const kCan[] = { "ok", "error_passive", "bus_off", "absent", "down" };
	w.beginMessage(at("/devices"), "ss");
	w.s(hal::deviceStateName(r.trigger));
	w.s(kCan[r.canState > 4 ? 3 : r.canState]);
	w.endMessage();
	static const char *const kModel[] = { "ok", "trial", "fallback" };
	const char slot[2] = { r.modelSlot, 0 };
	char id[sizeof(r.modelId)];
	std::snprintf(id, sizeof(id), "%s", r.modelId);
	w.beginMessage(at("/model"), "sisssh");
	w.s(slot);
	w.i(int32_t(r.modelVersion));
	w.s(r.signatureState == 1 ? "verified" : "unchecked");
	w.s(kModel[r.modelState > 2 ? 0 : r.modelState]);
	w.s(id);
	w.h(int64_t(r.modelCreatedS));
	w.endMessage();
	return w.ok() ? w.size() : 0;
}

Status OscSink::publishStatus(const hal::StatusRecord &r)
{
	if (fd_ < 0)
		return Status::error(-EBUSY, "osc: publishStatus() needs an open sink");
	const size_t n = encodeStatus(r, statusBuf_, sizeof(statusBuf_));
	if (n == 0)
		return Status::error(-EMSGSIZE, "osc: status bundle larger than one datagram");
	const int sent = io_.sendTo(fd_, statusBuf_, n, to_);
	if (sent >= 0) {
		++statusSent_;
		return Status::ok();
	}
	++statusDropped_;
	if (sent == -EAGAIN || sent == -ENOBUFS)
		return Status::ok();
	return Status::error(sent, "osc: status send failed");
}

} // namespace pirouette::udp
