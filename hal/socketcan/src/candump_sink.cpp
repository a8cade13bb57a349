// SPDX-License-Identifier: Apache-2.0
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "pirouette/common/log.h"
#include "pirouette/socketcan/sinks.h"

namespace pirouette::socketcan {

CandumpSink::CandumpSink(hal::Clock &clock, const char *interfaceName) : clock_(clock)
{
	std::snprintf(ifname_, sizeof(ifname_), "%s", interfaceName);
}

CandumpSink::~CandumpSink() { close(); }

Status CandumpSink::open(const char *path)
{
	close();
	int fd = ::open(path, O_WRONLY | O_CREAT | O_TRUNC | O_NONBLOCK | O_CLOEXEC, 0644);
	if (fd < 0) {
		PLOG(Can, Error, "candump: cannot open %s: %s", path, std::strerror(errno));
		return Status::error(-errno, "candump: cannot open the log file");
	}
	fd_ = fd;
	owned_ = true;
	return Status::ok();
}

void CandumpSink::attach(int fd)
{
	close();
	fd_ = fd;
	owned_ = false;
}

void CandumpSink::close()
{
	if (fd_ >= 0 && owned_)
		::close(fd_);
	fd_ = -1;
}

int CandumpSink::formatLine(char *buf, size_t size, int64_t timeNs, const char *ifname, const CanFrame &f)
{
	static const char kHex[] = "0123456789ABCDEF";
	int64_t us = timeNs / 1000;
	int n = std::snprintf(buf, size, "(%lld.%06lld) %s %03X#", static_cast<long long>(us / 1000000),
			      static_cast<long long>(us % 1000000), ifname, f.id & 0x7ff);
	if (n < 0 || static_cast<size_t>(n) + 2u * f.len + 1 > size)
		return -1;
	for (unsigned i = 0; i < f.len && i < 8; ++i) {
		buf[n++] = kHex[f.data[i] >> 4];
		buf[n++] = kHex[f.data[i] & 15];
	}
	buf[n] = '\0';
	return n;
}

Status CandumpSink::publish(const hal::PoseMessage &pose)
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (fd_ < 0)
		return Status::error(-EBUSY, "candump: publish() needs an open log");
	hal::PoseMessage m = pose;
	if (m.publishNs == 0)
		m.publishNs = clock_.nowNs();
	CanFrame frames[kFramesPerPose];
	encodePose(m, drops_, frames);
	size_t len = 0;
	for (const CanFrame &f : frames) {
		int n = formatLine(buf_ + len, sizeof(buf_) - len - 1, m.publishNs, ifname_, f);
		if (n < 0)
			return Status::error(-EOVERFLOW, "candump: line buffer too small");
		len += static_cast<size_t>(n);
		buf_[len++] = '\n';
	}
	// One write per pose keeps lines whole; a short or failed write (full
	// disk, a FIFO nobody reads) drops the pose rather than block.
	ssize_t w = ::write(fd_, buf_, len);
	if (w != static_cast<ssize_t>(len)) {
		++dropped_;
		drops_ += kFramesPerPose;
		return Status::error(w < 0 ? -errno : -EIO, "candump: write failed, pose dropped");
	}
	return Status::ok();
}

Status CandumpSink::publishStatus(const hal::StatusRecord &r)
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (fd_ < 0)
		return Status::error(-EBUSY, "candump: publishStatus() needs an open log");
	CanFrame f;
	encodeStatus(r, f);
	const int n = formatLine(buf_, sizeof(buf_) - 1, r.publishNs ? r.publishNs : clock_.nowNs(), ifname_, f);
	if (n < 0)
		return Status::error(-EOVERFLOW, "candump: line buffer too small");
	buf_[n] = '\n';
	const ssize_t w = ::write(fd_, buf_, static_cast<size_t>(n) + 1);
	if (w != n + 1) {
		++drops_;
		return Status::error(w < 0 ? -errno : -EIO, "candump: write failed, status frame dropped");
	}
	return Status::ok();
}

} // namespace pirouette::socketcan
