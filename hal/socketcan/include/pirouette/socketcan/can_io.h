// SPDX-License-Identifier: Apache-2.0
#pragma once

#include "pirouette/socketcan/encoder.h"

namespace pirouette::socketcan {

// The system-call boundary of the SocketCAN sink, so tests use a fake socket.
// Returns >= 0 or a negative errno.
class CanIo
{
public:
	virtual ~CanIo() = default;
	// A non-blocking CAN_RAW socket bound to ifname that also receives error
	// frames (bus-off, controller problems). Returns the fd.
	virtual int open(const char *ifname) = 0;
	virtual int close(int fd) = 0;
	// 0 when the frame was queued in the kernel; -EAGAIN / -ENOBUFS when the
	// device queue is full; -ENETDOWN when the interface is down.
	virtual int write(int fd, const CanFrame &frame) = 0;
	// Reads one received frame without blocking: 1 read, 0 nothing pending.
	// errorFrame tells whether it is an error frame (CAN_ERR_FLAG), and then
	// frame.id holds the error class bits (CAN_ERR_*).
	virtual int read(int fd, CanFrame &frame, bool &errorFrame) = 0;
};

class SystemCanIo final : public CanIo
{
public:
	int open(const char *ifname) override;
	int close(int fd) override;
	int write(int fd, const CanFrame &frame) override;
	int read(int fd, CanFrame &frame, bool &errorFrame) override;
};

} // namespace pirouette::socketcan
