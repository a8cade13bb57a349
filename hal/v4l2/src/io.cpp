// SPDX-License-Identifier: Apache-2.0
#include "pirouette/v4l2/io.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <ctime>

namespace pirouette::v4l2 {

int SystemV4l2Io::open(const char *path, int flags)
{
	int fd = ::open(path, flags | O_CLOEXEC);
	return fd < 0 ? -errno : fd;
}

int SystemV4l2Io::close(int fd) { return ::close(fd) < 0 ? -errno : 0; }

int SystemV4l2Io::ioctl(int fd, unsigned long request, void *arg)
{
	int r;
	// A signal must not turn into a spurious driver error.
	do {
		r = ::ioctl(fd, request, arg);
	} while (r < 0 && errno == EINTR);
	return r < 0 ? -errno : r;
}

void *SystemV4l2Io::mmap(size_t length, int fd, off_t offset)
{
	void *p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
	return p == MAP_FAILED ? nullptr : p;
}

int SystemV4l2Io::munmap(void *addr, size_t length) { return ::munmap(addr, length) < 0 ? -errno : 0; }

int SystemV4l2Io::poll(int fd, short events, int64_t timeoutNs)
{
	struct pollfd p = { fd, events, 0 };
	struct timespec ts = { static_cast<time_t>(timeoutNs / 1000000000), static_cast<long>(timeoutNs % 1000000000) };
	int r = ::ppoll(&p, 1, &ts, nullptr);
	if (r < 0)
		return errno == EINTR ? 0 : -errno;
	return r == 0 ? 0 : p.revents;
}

} // namespace pirouette::v4l2
