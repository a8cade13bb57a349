// SPDX-License-Identifier: Apache-2.0
#pragma once

// Devices that come and go while the box runs. A camera missing at start, or
// one that vanishes mid-run (-ENODEV), is not the end of the run: the frame
// loop goes on with the cameras it has (the frame-set assembler forms
// partial sets and the evidence stage uses the cameras that delivered),
// and a retrier thread -- never the frame loop's threads -- reconnects the
// device with a bounded exponential back-off. The same thread reopens a CAN
// interface that is down (SocketCanSink with backgroundReopen).
//
// Ownership of a camera passes between the two sides through one atomic
// state: Live (the acquisition thread dequeues from it), Lost (it reported
// -ENODEV; the acquisition thread only takes lent frames back), Down (no
// frame is lent: the retrier owns it, disconnects and connects it again).
// Nothing on the frame side allocates or makes a system call beyond the
// device's own dequeue/release.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "pirouette/hal/camera.h"
#include "pirouette/hal/status.h"

namespace pirouette::socketcan {
class SocketCanSink;
}

namespace pirouette::firmware {

struct RetryPolicy {
	int64_t initialNs = 500'000'000; // first retry after this, then doubling
	int64_t maxNs = 8'000'000'000;   // ... up to this interval
};

// How to (re)connect one camera; called on the retrier's thread only (and
// once by the board's build()).
class CameraConnector
{
public:
	virtual ~CameraConnector() = default;
	// Opens, configures and starts the device: camera() streams afterwards.
	// why: what failed, naming the device.
	virtual Status connect(std::string *why) = 0;
	// Stops and closes the device (no frame of it is lent).
	virtual void disconnect() = 0;
	virtual hal::Camera &camera() = 0;
};

class RetryingCamera final : public hal::Camera
{
public:
	RetryingCamera(CameraConnector &connector, std::string name) : connector_(connector), name_(std::move(name)) {}
	// Board build(): the first connection; on failure the camera starts Down
	// (the retrier connects it later) and why says what failed.
	Status connectFirst(std::string *why);

	// -- the frame side (the acquisition thread)
	const char *name() const override { return name_.c_str(); }
	hal::CameraState state() const override;
	// configure/start/stop: the connector configures and starts the device.
	Status configure(const hal::CameraConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override;
	// Live: the device's dequeue; -ENODEV from it makes the camera Lost.
	// Lost / Down: -ENODEV at once (the set goes out without this camera).
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;
	Status release(const hal::FrameBuffer &frame) override;

	// -- the retrier's side
	bool down() const { return state_.load(std::memory_order_acquire) == State::Down; }
	Status reconnect(std::string *why);

	// -- any thread
	hal::DeviceState deviceState() const
	{
		return state_.load(std::memory_order_acquire) == State::Live ? hal::DeviceState::Ok
									     : hal::DeviceState::Reconnecting;
	}
	uint64_t reconnects() const { return reconnects_.load(std::memory_order_relaxed); }
	uint64_t losses() const { return losses_.load(std::memory_order_relaxed); }

private:
	enum class State : uint8_t { Live, Lost, Down };
	void handOverIfIdle();

	CameraConnector &connector_;
	std::string name_;
	std::atomic<State> state_{ State::Down };
	uint32_t lent_ = 0; // frames out of the device (acquisition thread only)
	std::atomic<uint64_t> reconnects_{ 0 }, losses_{ 0 };
};

// The thread that reconnects what is down: cameras (RetryingCamera) and the
// CAN interface. Each device has its own back-off (RetryPolicy), reset when
// it comes back. Wakes every 50 ms; a stop() returns within that.
class DeviceRetrier
{
public:
	explicit DeviceRetrier(const RetryPolicy &policy) : policy_(policy) {}
	~DeviceRetrier() { stop(); }
	// Before start(); at most kMaxDevices in all.
	bool addCamera(RetryingCamera &camera);
	bool addCan(socketcan::SocketCanSink &sink, std::string name);
	void start();
	void stop();
	uint64_t attempts() const { return attempts_.load(std::memory_order_relaxed); }

	static constexpr int kMaxDevices = 12;

private:
	struct Device {
		RetryingCamera *camera = nullptr;
		socketcan::SocketCanSink *can = nullptr;
		std::string name;
		int64_t backoffNs = 0, nextNs = 0;
		bool wasDown = false;
	};
	void run();
	void poll(Device &d, int64_t nowNs);

	RetryPolicy policy_;
	std::array<Device, kMaxDevices> devices_{};
	int count_ = 0;
	std::thread thread_;
	std::mutex mutex_;
	std::condition_variable cv_;
	bool stop_ = false;
	std::atomic<uint64_t> attempts_{ 0 };
};

} // namespace pirouette::firmware
