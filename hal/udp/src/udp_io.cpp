// SPDX-License-Identifier: Apache-2.0
#include "pirouette/udp/udp_io.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace pirouette::udp {

bool parseIpv4(const char *text, uint32_t &addrBe)
{
	struct in_addr a;
	if (inet_pton(AF_INET, text, &a) != 1)
		return false;
	addrBe = a.s_addr;
	return true;
}

bool resolveIpv4(const char *host, uint32_t &addrBe, const char **why)
{
	if (parseIpv4(host, addrBe))
		return true;
	const char *reason = "host name does not resolve";
	if (!host || !*host) {
		reason = "empty host name";
	} else {
		struct addrinfo hints;
		std::memset(&hints, 0, sizeof(hints));
		hints.ai_family = AF_INET;
		hints.ai_socktype = SOCK_DGRAM;
		struct addrinfo *res = nullptr;
		const int rc = ::getaddrinfo(host, nullptr, &hints, &res);
		if (rc == 0 && res && res->ai_addr && res->ai_family == AF_INET) {
			addrBe = reinterpret_cast<const struct sockaddr_in *>(res->ai_addr)->sin_addr.s_addr;
			::freeaddrinfo(res);
			return true;
		}
		if (res)
			::freeaddrinfo(res);
		switch (rc) {
		case EAI_NONAME:
#ifdef EAI_NODATA
		case EAI_NODATA:
#endif
			reason = "host name does not resolve (no such host)";
			break;
		case EAI_ADDRFAMILY:
			reason = "host name has no IPv4 address";
			break;
		case EAI_AGAIN:
			reason = "host name does not resolve (temporary DNS failure; retry or use an IPv4 address)";
			break;
		default:
			reason = "host name does not resolve";
			break;
		}
	}
	if (why)
		*why = reason;
	return false;
}

int SystemUdpIo::open(const SocketOptions &o)
{
	int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return -errno;
	if (o.multicast) {
		unsigned char ttl = o.ttl;
		unsigned char loop = o.loop ? 1 : 0;
		if (::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof(ttl)) < 0 ||
		    ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof(loop)) < 0) {
			int e = -errno;
			::close(fd);
			return e;
		}
		if (o.interfaceBe) {
			struct in_addr ifa;
			ifa.s_addr = o.interfaceBe;
			if (::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &ifa, sizeof(ifa)) < 0) {
				int e = -errno;
				::close(fd);
				return e;
			}
		}
	}
	return fd;
}

int SystemUdpIo::close(int fd) { return ::close(fd) < 0 ? -errno : 0; }

int SystemUdpIo::sendTo(int fd, const void *data, size_t size, const Endpoint &to)
{
	struct sockaddr_in sa;
	std::memset(&sa, 0, sizeof(sa));
	sa.sin_family = AF_INET;
	sa.sin_port = htons(to.port);
	sa.sin_addr.s_addr = to.addrBe;
	ssize_t r = ::sendto(fd, data, size, MSG_DONTWAIT | MSG_NOSIGNAL,
			     reinterpret_cast<const struct sockaddr *>(&sa), sizeof(sa));
	return r < 0 ? -errno : static_cast<int>(r);
}

} // namespace pirouette::udp
