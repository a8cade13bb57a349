// SPDX-License-Identifier: Apache-2.0
#include "roots/device_retry.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <ctime>

#include "pirouette/common/log.h"
#include "pirouette/socketcan/sinks.h"

namespace pirouette::firmware {

namespace {
int64_t monotonicNs()
{
	timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
} // namespace

// ---- RetryingCamera ----

Status RetryingCamera::connectFirst(std::string *why)
{
	Status s = connector_.connect(why);
	state_.store(s ? State::Live : State::Down, std::memory_order_release);
	return s;
}

hal::CameraState RetryingCamera::state() const
{
	return state_.load(std::memory_order_acquire) == State::Live ? connector_.camera().state()
								     : hal::CameraState::Recovering;
}

Status RetryingCamera::stop()
{
	// Live: the acquisition thread owns it (the run is over when this is
	// called); Down: the retrier's, which has stopped by then.
	if (state_.load(std::memory_order_acquire) == State::Live)
		return connector_.camera().stop();
	return Status::ok();
}

void RetryingCamera::handOverIfIdle()
{
	if (lent_ == 0 && state_.load(std::memory_order_relaxed) == State::Lost)
		state_.store(State::Down, std::memory_order_release);
}

Status RetryingCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	if (state_.load(std::memory_order_acquire) == State::Live) {
		const Status s = connector_.camera().dequeue(out, timeoutNs);
		if (s) {
			++lent_;
			return s;
		}
		if (s.code() != -ENODEV)
			return s;
		losses_.fetch_add(1, std::memory_order_relaxed);
		state_.store(State::Lost, std::memory_order_release);
		PLOG(Camera, Warn, "camera %s is gone (%s); the box runs on without it, reconnecting in the background",
		     name_.c_str(), s.message());
	}
	handOverIfIdle();
	return Status::error(-ENODEV, "camera is reconnecting");
}

Status RetryingCamera::release(const hal::FrameBuffer &frame)
{
	if (lent_ == 0)
		return Status::error(-EINVAL, "retrying camera: release() without a lent frame");
	// Live or Lost: the device still knows the frame (a lost V4L2 device
	// keeps its mappings until every lent buffer is back).
	const Status s = connector_.camera().release(frame);
	--lent_;
	handOverIfIdle();
	return s;
}

Status RetryingCamera::reconnect(std::string *why)
{
	if (!down())
		return Status::error(-EBUSY, "retrying camera: reconnect() needs state Down");
	connector_.disconnect();
	Status s = connector_.connect(why);
	if (!s)
		return s;
	reconnects_.fetch_add(1, std::memory_order_relaxed);
	state_.store(State::Live, std::memory_order_release);
	return s;
}

// ---- DeviceRetrier ----

bool DeviceRetrier::addCamera(RetryingCamera &camera)
{
	if (count_ >= kMaxDevices)
		return false;
	Device &d = devices_[size_t(count_++)];
	d.camera = &camera;
	d.name = std::string("camera ") + camera.name();
	return true;
}

bool DeviceRetrier::addCan(socketcan::SocketCanSink &sink, std::string name)
{
	if (count_ >= kMaxDevices)
		return false;
	Device &d = devices_[size_t(count_++)];
	d.can = &sink;
	d.name = std::move(name);
	return true;
}

void DeviceRetrier::start()
{
	stop();
	{
		std::lock_guard<std::mutex> lock(mutex_);
		stop_ = false;
	}
	thread_ = std::thread([this] { run(); });
}

void DeviceRetrier::stop()
{
	{
		std::lock_guard<std::mutex> lock(mutex_);
		stop_ = true;
	}
	cv_.notify_all();
	if (thread_.joinable())
		thread_.join();
}

void DeviceRetrier::poll(Device &d, int64_t now)
{
	const bool isDown = d.camera ? d.camera->down() : !d.can->up();
	if (!isDown) {
		d.wasDown = false;
		return;
	}
	if (!d.wasDown) {
		// Just went down: the first try after the initial interval.
		d.wasDown = true;
		d.backoffNs = policy_.initialNs;
		d.nextNs = now + d.backoffNs;
		return;
	}
	if (now < d.nextNs)
		return;
	attempts_.fetch_add(1, std::memory_order_relaxed);
	std::string why;
	Status s = d.camera ? d.camera->reconnect(&why) : d.can->reopen();
	if (s) {
		PLOG(Loop, Info, "%s is back", d.name.c_str());
		d.wasDown = false;
		return;
	}
	d.backoffNs = std::min(policy_.maxNs, 2 * d.backoffNs);
	d.nextNs = now + d.backoffNs;
	PLOG(Loop, Warn, "%s: still missing (%s); next try in %.1f s", d.name.c_str(),
	     why.empty() ? s.message() : why.c_str(), double(d.backoffNs) * 1e-9);
}

void DeviceRetrier::run()
{
	std::unique_lock<std::mutex> lock(mutex_);
	while (!stop_) {
		lock.unlock();
		const int64_t now = monotonicNs();
		for (int i = 0; i < count_; ++i)
			poll(devices_[size_t(i)], now);
		lock.lock();
		cv_.wait_for(lock, std::chrono::milliseconds(50), [this] { return stop_; });
	}
}

} // namespace pirouette::firmware
