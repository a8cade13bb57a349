// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>

namespace pirouette::udp {

// The system-call boundary of the UDP sink (tests use a fake for the error
// paths, and the real one over loopback). >= 0 or a negative errno.
class UdpIo
{
public:
	struct Endpoint {
		uint32_t addrBe = 0; // IPv4, network byte order
		uint16_t port = 0;   // host byte order
	};
	struct SocketOptions {
		bool multicast = false;
		uint8_t ttl = 1;          // multicast hops (1 = this subnet)
		bool loop = true;         // receive our multicast on this host too
		uint32_t interfaceBe = 0; // multicast out-interface address, 0 = default route
	};
	virtual ~UdpIo() = default;
	// A non-blocking UDP socket; returns the fd.
	virtual int open(const SocketOptions &options) = 0;
	virtual int close(int fd) = 0;
	// Sends one datagram without blocking: bytes sent, -EAGAIN/-ENOBUFS when
	// the socket buffer is full, other errnos as they come.
	virtual int sendTo(int fd, const void *data, size_t size, const Endpoint &to) = 0;
};

class SystemUdpIo final : public UdpIo
{
public:
	int open(const SocketOptions &options) override;
	int close(int fd) override;
	int sendTo(int fd, const void *data, size_t size, const Endpoint &to) override;
};

// Parses a dotted IPv4 address; false on bad input.
bool parseIpv4(const char *text, uint32_t &addrBe);

// A dotted IPv4 address as it is, or a host name ("localhost",
// "stage-pc.local") resolved with getaddrinfo (AF_INET; the first address).
// For init only: it may block on DNS and allocates. On failure returns
// false and `why` (static text) says why: no such host, a temporary DNS
// failure, no IPv4 address.
bool resolveIpv4(const char *host, uint32_t &addrBe, const char **why);

} // namespace pirouette::udp
