// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace pirouette::v4l2 {

// The system-call boundary of the V4L2 backend. The camera only talks to the
// kernel through this, so the host tests substitute a fake device that
// implements the ioctls the backend uses (and their error paths).
// Every call returns >= 0 on success or a negative errno (never sets errno).
class V4l2Io
{
public:
	virtual ~V4l2Io() = default;
	virtual int open(const char *path, int flags) = 0; // fd
	virtual int close(int fd) = 0;
	virtual int ioctl(int fd, unsigned long request, void *arg) = 0;
	// Returns nullptr on failure (the errno is not needed by the caller).
	virtual void *mmap(size_t length, int fd, off_t offset) = 0;
	virtual int munmap(void *addr, size_t length) = 0;
	// Waits up to timeoutNs (>= 0) for events on fd; returns the revents
	// (0 on timeout).
	virtual int poll(int fd, short events, int64_t timeoutNs) = 0;
};

// The real kernel.
class SystemV4l2Io final : public V4l2Io
{
public:
	int open(const char *path, int flags) override;
	int close(int fd) override;
	int ioctl(int fd, unsigned long request, void *arg) override;
	void *mmap(size_t length, int fd, off_t offset) override;
	int munmap(void *addr, size_t length) override;
	int poll(int fd, short events, int64_t timeoutNs) override;
};

} // namespace pirouette::v4l2
