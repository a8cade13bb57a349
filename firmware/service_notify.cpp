// SPDX-License-Identifier: Apache-2.0
#include "service_notify.h"

#include <fcntl.h>
#include <stddef.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pirouette::firmware {

static_assert(sizeof(sockaddr_un) <= 112, "ServiceNotifier::addr_ holds a sockaddr_un");

ServiceNotifier::~ServiceNotifier()
{
	if (fd_ >= 0)
		::close(fd_);
}

Status ServiceNotifier::init()
{
	const char *name = std::getenv("NOTIFY_SOCKET");
	if (!name || !*name)
		return Status::ok();
	sockaddr_un sa{};
	sa.sun_family = AF_UNIX;
	const size_t n = std::strlen(name);
	if ((name[0] != '/' && name[0] != '@') || n >= sizeof(sa.sun_path))
		return Status::error(-EINVAL, "NOTIFY_SOCKET: expected an absolute path or @abstract name");
	std::memcpy(sa.sun_path, name, n);
	if (name[0] == '@')
		sa.sun_path[0] = '\0'; // abstract namespace: the length, not a NUL, ends the name
	addrLen_ = static_cast<unsigned>(offsetof(sockaddr_un, sun_path) + n + (name[0] == '/' ? 1 : 0));
	std::memcpy(addr_, &sa, sizeof(sa));
	fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd_ < 0)
		return Status::error(-errno, "NOTIFY_SOCKET: socket() failed");

	const char *usec = std::getenv("WATCHDOG_USEC");
	const char *pid = std::getenv("WATCHDOG_PID");
	if (usec && *usec && (!pid || !*pid || std::strtoll(pid, nullptr, 10) == ::getpid())) {
		char *end = nullptr;
		const long long us = std::strtoll(usec, &end, 10);
		if (*end || us <= 0 || us > 3600LL * 1000000)
			return Status::error(-EINVAL, "WATCHDOG_USEC: expected microseconds in 1..3600e6");
		watchdogNs_ = us * 1000;
	}
	return Status::ok();
}

Status ServiceNotifier::send(const char *message)
{
	if (fd_ < 0)
		return Status::ok();
	const ssize_t n = ::sendto(fd_, message, std::strlen(message), MSG_NOSIGNAL,
				   reinterpret_cast<const sockaddr *>(addr_), addrLen_);
	if (n < 0)
		return Status::error(-errno, "NOTIFY_SOCKET: sendto() failed");
	return Status::ok();
}

Status ServiceNotifier::ready() { return send("READY=1"); }

Status ServiceNotifier::stopping() { return send("STOPPING=1"); }

Status ServiceNotifier::watchdog(int64_t nowNs)
{
	if (fd_ < 0 || watchdogNs_ == 0)
		return Status::ok();
	if (lastPingNs_ != INT64_MIN && nowNs - lastPingNs_ < watchdogNs_ / 2)
		return Status::ok();
	lastPingNs_ = nowNs;
	return send("WATCHDOG=1");
}

Status ServiceNotifier::status(const char *text)
{
	if (fd_ < 0)
		return Status::ok();
	if (std::strchr(text, '\n'))
		return Status::error(-EINVAL, "STATUS: one line expected");
	std::snprintf(buf_, sizeof(buf_), "STATUS=%s", text);
	return send(buf_);
}

} // namespace pirouette::firmware
