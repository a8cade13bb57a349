// SPDX-License-Identifier: Apache-2.0
#pragma once

// The systemd service-manager notification protocol (sd_notify(3)), written
// against the socket protocol itself so the box links no libsystemd: a
// datagram of "KEY=VALUE\n" lines to the AF_UNIX socket named by
// $NOTIFY_SOCKET (a path, or '@' for the abstract namespace). Without
// $NOTIFY_SOCKET (not started by systemd, or Type= is not notify) every call
// is a cheap no-op. After init() no call allocates: messages are formatted
// into a member buffer and sent with one non-blocking sendto().

#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::firmware {

class ServiceNotifier
{
public:
	ServiceNotifier() = default;
	~ServiceNotifier();
	ServiceNotifier(const ServiceNotifier &) = delete;
	ServiceNotifier &operator=(const ServiceNotifier &) = delete;

	// Reads $NOTIFY_SOCKET and $WATCHDOG_USEC / $WATCHDOG_PID (the watchdog
	// applies only when WATCHDOG_PID is absent or this process). An invalid
	// socket name is an error; no socket is not.
	Status init();
	bool active() const { return fd_ >= 0; }
	// WatchdogSec= of the unit in ns (0: no watchdog); ping at least twice
	// per interval.
	int64_t watchdogIntervalNs() const { return watchdogNs_; }

	Status ready(); // READY=1: the first complete frame set was processed
	// WATCHDOG=1 at most once per watchdogIntervalNs()/2 of nowNs: call it
	// whenever the loop made progress; a loop that stops calling it is
	// restarted by systemd (Restart=on-failure).
	Status watchdog(int64_t nowNs);
	// STATUS=<text>: one line, truncated to the buffer; no newline allowed.
	Status status(const char *text);
	Status stopping(); // STOPPING=1

	// Sends one datagram as it is (tests and the calls above).
	Status send(const char *message);

private:
	int fd_ = -1;
	int64_t watchdogNs_ = 0;
	int64_t lastPingNs_ = INT64_MIN;
	unsigned addrLen_ = 0;
	alignas(8) unsigned char addr_[112] = {}; // struct sockaddr_un
	char buf_[256] = {};
};

} // namespace pirouette::firmware
