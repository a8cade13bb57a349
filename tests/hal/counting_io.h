// SPDX-License-Identifier: Apache-2.0
#pragma once

// Fake CAN and UDP sockets that count what is sent and never allocate: the
// system-call boundary of the sinks in the no-allocation tests (hardware
// path and frame loop).

#include <cstddef>
#include <cstdint>

#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"

namespace pirouette::hal::test {

class CountingCanIo : public socketcan::CanIo
{
public:
	int open(const char *) override { return 3; }
	int close(int) override { return 0; }
	int write(int, const socketcan::CanFrame &) override { return ++frames, 0; }
	int read(int, socketcan::CanFrame &, bool &) override { return 0; }
	uint64_t frames = 0;
};

class CountingUdpIo : public udp::UdpIo
{
public:
	int open(const SocketOptions &) override { return 4; }
	int close(int) override { return 0; }
	int sendTo(int, const void *, size_t n, const Endpoint &) override
	{
		++datagrams;
		return static_cast<int>(n);
	}
	uint64_t datagrams = 0;
};

} // namespace pirouette::hal::test
