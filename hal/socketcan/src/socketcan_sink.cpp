// SPDX-License-Identifier: Apache-2.0
#include <linux/can/error.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "pirouette/common/log.h"
#include "pirouette/socketcan/sinks.h"

namespace pirouette::socketcan {

SocketCanSink::SocketCanSink(CanIo &io, hal::Clock &clock, const CanSinkOptions &options)
	: io_(io), clock_(clock), options_(options)
{
	options_.interface[sizeof(options_.interface) - 1] = '\0';
}

SocketCanSink::~SocketCanSink() { close(); }

Status SocketCanSink::open()
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (state_ != CanSinkState::Closed)
		return Status::error(-EBUSY, "socketcan: open() needs state Closed");
	int fd = io_.open(options_.interface);
	if (fd < 0) {
		PLOG(Can, Error, "socketcan: cannot open %s: %s", options_.interface, std::strerror(-fd));
		return Status::error(fd, "socketcan: cannot open the CAN interface");
	}
	fd_ = fd;
	state_ = CanSinkState::Open;
	return Status::ok();
}

Status SocketCanSink::openOrRecover()
{
	if (state() != CanSinkState::Closed)
		return Status::error(-EBUSY, "socketcan: openOrRecover() needs state Closed");
	if (open())
		return Status::ok();
	std::lock_guard<std::mutex> lock(mutex_);
	++stats_.netDown;
	PLOG(Can, Warn, "socketcan: %s is not there; running without it, reopening every %lld ms", options_.interface,
	     static_cast<long long>(options_.reopenIntervalNs / 1000000));
	state_ = CanSinkState::Recovering;
	nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
	return Status::ok();
}

Status SocketCanSink::reopen()
{
	if (state() != CanSinkState::Recovering)
		return up() ? Status::ok() : Status::error(-EBUSY, "socketcan: not open");
	// The socket calls run outside the lock: the frame thread does not
	// touch fd_ while Recovering, and never waits for them.
	const int fd = io_.open(options_.interface);
	if (fd < 0)
		return Status::error(-ENETDOWN, "socketcan: interface still down");
	std::lock_guard<std::mutex> lock(mutex_);
	if (state_ != CanSinkState::Recovering) {
		io_.close(fd);
		return Status::ok();
	}
	fd_ = fd;
	state_.store(CanSinkState::Open, std::memory_order_release);
	PLOG(Can, Info, "socketcan: %s is back", options_.interface);
	return Status::ok();
}

void SocketCanSink::close()
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (fd_ >= 0)
		io_.close(fd_);
	fd_ = -1;
	count_ = 0;
	state_ = CanSinkState::Closed;
}

void SocketCanSink::push(const CanFrame &f)
{
	if (count_ == kQueueFrames) {
		head_ = (head_ + 1) % kQueueFrames;
		--count_;
		++stats_.framesDropped;
	}
	ring_[(head_ + count_) % kQueueFrames] = f;
	++count_;
}

void SocketCanSink::lostInterface()
{
	++stats_.netDown;
	PLOG(Can, Warn, "socketcan: %s is down, reopening every %lld ms", options_.interface,
	     static_cast<long long>(options_.reopenIntervalNs / 1000000));
	io_.close(fd_);
	fd_ = -1;
	state_ = CanSinkState::Recovering;
	nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
}

void SocketCanSink::readErrors()
{
	// Bounded: the error filter lets few frames through.
	for (int i = 0; i < 16; ++i) {
		CanFrame f;
		bool err = false;
		int r = io_.read(fd_, f, err);
		if (r <= 0)
			return;
		if (!err)
			continue;
		if (f.id & CAN_ERR_BUSOFF) {
			if (state_ != CanSinkState::BusOff)
				PLOG(Can, Warn, "socketcan: %s bus-off", options_.interface);
			++stats_.busOff;
			state_ = CanSinkState::BusOff;
		}
		if (f.id & CAN_ERR_CRTL)
			++stats_.controllerErrors;
		if ((f.id & CAN_ERR_RESTARTED) && state_ == CanSinkState::BusOff) {
			++stats_.restarts;
			state_ = CanSinkState::Open;
		}
	}
}

Status SocketCanSink::flush()
{
	while (count_ > 0) {
		int r = io_.write(fd_, ring_[head_]);
		if (r == 0) {
			head_ = (head_ + 1) % kQueueFrames;
			--count_;
			++stats_.framesSent;
			if (state_ == CanSinkState::BusOff) {
				// Frames go out again: the controller is back.
				++stats_.restarts;
				state_ = CanSinkState::Open;
			}
			continue;
		}
		switch (-r) {
		case EAGAIN:
		case ENOBUFS:
			// Kernel/device queue full (or bus-off): keep ours, try later.
			++stats_.noBuffers;
			return Status::ok();
		case ENETDOWN:
		case ENODEV:
		case ENXIO:
			lostInterface();
			return Status::error(r, "socketcan: interface down");
		default:
			++stats_.writeErrors;
			head_ = (head_ + 1) % kQueueFrames;
			--count_;
			++stats_.framesDropped;
			return Status::error(r, "socketcan: write failed");
		}
	}
	return Status::ok();
}

Status SocketCanSink::service()
{
	std::lock_guard<std::mutex> lock(mutex_);
	return serviceLocked();
}

Status SocketCanSink::serviceLocked()
{
	if (state_ == CanSinkState::Closed)
		return Status::error(-EBUSY, "socketcan: not open");
	if (state_ == CanSinkState::Recovering) {
		if (options_.backgroundReopen || clock_.nowNs() < nextReopenNs_)
			return Status::error(-ENETDOWN, "socketcan: interface down, waiting to reopen");
		int fd = io_.open(options_.interface);
		if (fd < 0) {
			nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
			return Status::error(-ENETDOWN, "socketcan: interface down, waiting to reopen");
		}
		fd_ = fd;
		state_ = CanSinkState::Open;
		PLOG(Can, Info, "socketcan: %s is back", options_.interface);
	}
	readErrors();
	return flush();
}

Status SocketCanSink::publish(const hal::PoseMessage &pose)
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (state_ == CanSinkState::Closed)
		return Status::error(-EBUSY, "socketcan: publish() needs an open sink");
	hal::PoseMessage m = pose;
	if (m.publishNs == 0)
		m.publishNs = clock_.nowNs();
	CanFrame frames[kFramesPerPose];
	encodePose(m, stats_.framesDropped, frames);
	for (const CanFrame &f : frames)
		push(f);
	++stats_.poses;
	return serviceLocked();
}

Status SocketCanSink::publishStatus(const hal::StatusRecord &r)
{
	std::lock_guard<std::mutex> lock(mutex_);
	if (state_ == CanSinkState::Closed)
		return Status::error(-EBUSY, "socketcan: publishStatus() needs an open sink");
	CanFrame f;
	encodeStatus(r, f);
	push(f);
	return serviceLocked();
}

} // namespace pirouette::socketcan
