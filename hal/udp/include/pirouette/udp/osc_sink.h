// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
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
		Vmc,       // VMC protocol (Virtual Motion Capture): /VMC/Ext/...
	};
	Schema schema = Schema::Pirouette;
	char host[40] = "127.0.0.1"; // unicast or multicast (224.0.0.0/4) IPv4
	uint16_t port = 9000;        // VMC receivers listen on 39539 by default
	uint8_t multicastTtl = 1;
	bool multicastLoop = true;
	char multicastInterface[40] = ""; // local address, empty = default route
	char root[32] = "/pirouette";     // address prefix of the native schema
};

struct OscSinkStats {
	uint64_t sent = 0;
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
	const OscSinkStats &stats() const { return stats_; }

	// Encodes without sending (tests, tools). Returns the bundle size, 0 on overflow.
	size_t encode(const hal::PoseMessage &pose, uint8_t *buf, size_t capacity) const;

private:
	void encodeNative(const hal::PoseMessage &pose, OscWriter &w) const;
	void encodeVmc(const hal::PoseMessage &pose, OscWriter &w) const;

	UdpIo &io_;
	hal::Clock &clock_;
	OscSinkOptions options_;
	UdpIo::Endpoint to_{};
	int fd_ = -1;
	uint8_t buf_[kMaxDatagram] = {};
	OscSinkStats stats_{};
};

} // namespace pirouette::udp
