// SPDX-License-Identifier: Apache-2.0
#include "pirouette/udp/osc_sink.h"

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
}

OscSink::~OscSink() { close(); }

Status OscSink::open()
{
	if (fd_ >= 0)
		return Status::error(-EBUSY, "osc: already open");
	uint32_t addr = 0;
	if (!parseIpv4(options_.host, addr)) {
		PLOG(Udp, Error, "osc: bad IPv4 address \"%s\"", options_.host);
		return Status::error(-EINVAL, "osc: destination is not an IPv4 address");
	}
	if (options_.port == 0)
		return Status::error(-EINVAL, "osc: destination port 0");
	if (options_.root[0] != '/')
		return Status::error(-EINVAL, "osc: address root must start with '/'");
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
	PLOG(Udp, Info, "osc: sending %s poses to %s:%u (%s)",
	     options_.schema == OscSinkOptions::Schema::Vmc ? "VMC" : "pirouette", options_.host,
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

void OscSink::encodeVmc(const hal::PoseMessage &p, OscWriter &w) const
{
	// VMC speaks Unity: left-handed, Y up, metres, quaternions x y z w.
	// Mirroring Z maps our right-handed Y-up frame: p -> (x, y, -z),
	// q(w, x, y, z) -> (w, -x, -y, z).
	auto pos = [&](const float *mm) {
		w.f(mm[0] * 0.001f);
		w.f(mm[1] * 0.001f);
		w.f(-mm[2] * 0.001f);
	};
	w.beginBundle();
	w.beginMessage("/VMC/Ext/OK", "i");
	w.i(p.status & hal::kPoseTracking ? 1 : 0);
	w.endMessage();
	w.beginMessage("/VMC/Ext/T", "f");
	w.f(static_cast<float>(static_cast<double>(p.exposureMidNs) * 1e-9));
	w.endMessage();
	w.beginMessage("/VMC/Ext/Root/Pos", "sfffffff");
	w.s("root");
	pos(p.rootPositionMm);
	w.f(-p.rootQuat[1]);
	w.f(-p.rootQuat[2]);
	w.f(p.rootQuat[3]);
	w.f(p.rootQuat[0]);
	w.endMessage();
	// No per-bone local rotations in the PoseMessage: joints go out as
	// virtual trackers (world position, identity rotation).
	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j) {
		w.beginMessage("/VMC/Ext/Tra/Pos", "sfffffff");
		w.s(kOscJointNames[j]);
		pos(p.jointsMm[j]);
		w.f(0.f);
		w.f(0.f);
		w.f(0.f);
		w.f(1.f);
		w.endMessage();
	}
}

size_t OscSink::encode(const hal::PoseMessage &pose, uint8_t *buf, size_t capacity) const
{
	OscWriter w(buf, capacity);
	if (options_.schema == OscSinkOptions::Schema::Vmc)
		encodeVmc(pose, w);
	else
		encodeNative(pose, w);
	return w.ok() ? w.size() : 0;
}

Status OscSink::publish(const hal::PoseMessage &pose)
{
	if (fd_ < 0)
		return Status::error(-EBUSY, "osc: publish() needs an open sink");
	hal::PoseMessage m = pose;
	if (m.publishNs == 0)
		m.publishNs = clock_.nowNs();
	size_t n = encode(m, buf_, sizeof(buf_));
	if (n == 0)
		return Status::error(-EMSGSIZE, "osc: bundle larger than one datagram");
	stats_.lastBytes = n;
	int r = io_.sendTo(fd_, buf_, n, to_);
	if (r >= 0) {
		++stats_.sent;
		return Status::ok();
	}
	if (r == -EAGAIN || r == -ENOBUFS) {
		++stats_.dropped;
		return Status::ok(); // dropping is the documented behaviour, not an error
	}
	++stats_.errors;
	PLOG(Udp, Debug, "osc: send failed: %s", std::strerror(-r));
	return Status::error(r, "osc: send failed");
}

} // namespace pirouette::udp
