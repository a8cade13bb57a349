// SPDX-License-Identifier: Apache-2.0
#include "pirouette/socketcan/can_io.h"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace pirouette::socketcan {

int SystemCanIo::open(const char *ifname)
{
	int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0)
		return -errno;
	struct ifreq ifr;
	std::memset(&ifr, 0, sizeof(ifr));
	std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
	if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
		int e = -errno;
		::close(fd);
		return e;
	}
	// We only send: receive no data frames, only error frames.
	::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0);
	can_err_mask_t errMask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED | CAN_ERR_TX_TIMEOUT;
	::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errMask, sizeof(errMask));
	struct sockaddr_can addr;
	std::memset(&addr, 0, sizeof(addr));
	addr.can_family = AF_CAN;
	addr.can_ifindex = ifr.ifr_ifindex;
	if (::bind(fd, reinterpret_cast<struct sockaddr *>(&addr), sizeof(addr)) < 0) {
		int e = -errno;
		::close(fd);
		return e;
	}
	return fd;
}

int SystemCanIo::close(int fd) { return ::close(fd) < 0 ? -errno : 0; }

int SystemCanIo::write(int fd, const CanFrame &frame)
{
	struct can_frame f;
	std::memset(&f, 0, sizeof(f));
	f.can_id = frame.id & CAN_SFF_MASK;
	f.can_dlc = frame.len > 8 ? 8 : frame.len;
	std::memcpy(f.data, frame.data, f.can_dlc);
	ssize_t r = ::write(fd, &f, sizeof(f));
	if (r < 0)
		return -errno;
	return r == sizeof(f) ? 0 : -EIO;
}

int SystemCanIo::read(int fd, CanFrame &frame, bool &errorFrame)
{
	struct can_frame f;
	ssize_t r = ::read(fd, &f, sizeof(f));
	if (r < 0)
		return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -errno;
	if (r != sizeof(f))
		return 0;
	errorFrame = (f.can_id & CAN_ERR_FLAG) != 0;
	// CAN_ERR_MASK and CAN_EFF_MASK are the same 29 bits: error class or identifier.
	frame.id = f.can_id & CAN_EFF_MASK;
	frame.len = f.can_dlc;
	std::memcpy(frame.data, f.data, 8);
	return 1;
}

} // namespace pirouette::socketcan
