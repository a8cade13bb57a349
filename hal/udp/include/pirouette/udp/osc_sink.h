// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
#include "pirouette/hal/status.h"
#include "pirouette/udp/osc.h"
#include "pirouette/udp/udp_io.h"

namespace pirouette::udp {

// One datagram per pose, sized for an Ethernet MTU without fragmentation.
inline constexpr size_t kMaxDatagram = 1472;

// Evaluation joint names as used in OSC addresses (same order as
// hal::PoseMessage::jointsMm; copied here because hal knows nothing of the
// body model).
extern const char *const kOscJointNames[hal::PoseMessage::kEvalJoints];

struct OscSinkOptions {
	enum class Schema : uint8_t {
		Pirouette, // the native /pirouette/... schema (docs/hardware.md)
		Vmc,       // VMC protocol v2.7 (Virtual Motion Capture): /VMC/Ext/...
	};
	Schema schema = Schema::Pirouette;
	// Unicast or multicast (224.0.0.0/4) IPv4 address, or a host name that
	// open() resolves once (getaddrinfo, IPv4).
	char host[256] = "127.0.0.1";
	uint16_t port = 9000; // VMC receivers listen on 39539 by default
	uint8_t multicastTtl = 1;
	bool multicastLoop = true;
	char multicastInterface[40] = ""; // local address, empty = default route
	char root[32] = "/pirouette";     // address prefix of the native schema
};

struct OscSinkStats {
	uint64_t sent = 0;    // datagrams (a native pose with bones is two)
	uint64_t dropped = 0; // socket buffer full (EAGAIN / ENOBUFS)
	uint64_t errors = 0;  // other send errors (no route, ...)
	size_t lastBytes = 0;
};

// Pose -> one OSC bundle -> one UDP datagram. Never blocks: a full socket
// buffer drops the pose and counts it.
class OscSink final : public hal::PoseSink
{
public:
	OscSink(UdpIo &io, hal::Clock &clock, const OscSinkOptions &options);
	~OscSink() override;
	const char *name() const override { return "osc"; }
	Status open();
	void close();
	Status publish(const hal::PoseMessage &pose) override;
	// The 1 Hz health record as one bundle under <root>/status (both
	// schemas; docs/integration.md, "Status message"). May be called from
	// another thread than publish(): it has its own buffer and counters.
	Status publishStatus(const hal::StatusRecord &r);
	// Encodes the status bundle without sending; returns its size, 0 on overflow.
	size_t encodeStatus(const hal::StatusRecord &r, uint8_t *buf, size_t capacity) const;
	uint64_t statusSent() const { return statusSent_; }
	uint64_t statusDropped() const { return statusDropped_; }
	const OscSinkStats &stats() const { return stats_; }

	// Datagrams (bundles) one pose goes out as: VMC 1; native 1, plus the
	// bone bundles when the pose carries humanoid bones (1 with the default
	// root, 2 with a root too long for all bones in one datagram).
	int datagrams(const hal::PoseMessage &pose) const;
	// Encodes bundle `part` (0 .. datagrams()-1) without sending (tests,
	// tools). Returns the bundle size, 0 on overflow or a bad part.
	size_t encode(const hal::PoseMessage &pose, int part, uint8_t *buf, size_t capacity) const;
	size_t encode(const hal::PoseMessage &pose, uint8_t *buf, size_t capacity) const
	{
		return encode(pose, 0, buf, capacity);
	}

	// /VMC/Ext/OK calibration state values (VMC protocol v2.5).
	static constexpr int kVmcCalibrating = 2;
	static constexpr int kVmcCalibrated = 3;

private:
	void encodeNative(const hal::PoseMessage &pose, OscWriter &w) const;
	void encodeNativeBones(const hal::PoseMessage &pose, int bundle, OscWriter &w) const;
	void encodeVmc(const hal::PoseMessage &pose, OscWriter &w) const;

	UdpIo &io_;
	hal::Clock &clock_;
	OscSinkOptions options_;
	UdpIo::Endpoint to_{};
	int fd_ = -1;
	int boneBundles_ = 1;
	uint8_t buf_[kMaxDatagram] = {};
	uint8_t statusBuf_[kMaxDatagram] = {};
	uint64_t statusSent_ = 0, statusDropped_ = 0;
	OscSinkStats stats_{};
};

} // namespace pirouette::udp
