// SPDX-License-Identifier: Apache-2.0
#pragma once

// Fake devices on CLOCK_MONOTONIC for the threaded loop (LoopRunner): a GPIO
// output line whose pulses "expose" every PulsedCamera (the real
// gpiod::GpioTrigger drives it), cameras that deliver each pulse's frame
// after exposure + readout, with their own mid-exposure stamps, and a
// processor that takes a fixed time. Shared by the loop tests and the cadence
// benchmark.

#include <array>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "pirouette/common/monotonic.h"
#include "pirouette/gpiod/gpio_line.h"
#include "pirouette/hal/camera.h"

#include "loop.h"

namespace pirouette::firmware::test {

// The pulses the line has driven (rising edges), for the cameras to see.
class PulseBoard
{
public:
	void pulse(int64_t t)
	{
		{
			std::lock_guard<std::mutex> l(m_);
			last_ = t;
			seq_++;
		}
		cv_.notify_all();
	}
	// Waits up to timeoutNs for a pulse after `afterSeq`; its seq and time.
	bool waitAfter(uint64_t afterSeq, int64_t timeoutNs, uint64_t &seq, int64_t &t)
	{
		std::unique_lock<std::mutex> l(m_);
		if (!cv_.wait_for(l, std::chrono::nanoseconds(timeoutNs), [&] { return seq_ > afterSeq; }))
			return false;
		seq = seq_;
		t = last_;
		return true;
	}

private:
	std::mutex m_;
	std::condition_variable cv_;
	uint64_t seq_ = 0;
	int64_t last_ = 0;
};

class PulseLine : public gpiod::GpioLine
{
public:
	explicit PulseLine(PulseBoard &b) : board_(b) {}
	std::atomic<bool> gone{ false }; // unplugged: every call -> -ENODEV
	int requestOutput(const char *, unsigned, bool, int) override { return gone ? -ENODEV : 0; }
	int requestEdges(const char *, unsigned, bool) override { return gone ? -ENODEV : 0; }
	int setValue(int v) override
	{
		if (gone)
			return -ENODEV;
		if (v)
			board_.pulse(common::monotonicNs());
		return 0;
	}
	int waitEdge(int64_t) override { return 0; }
	int readEdge(Edge &) override { return -EAGAIN; }
	void release() override {}

private:
	PulseBoard &board_;
};

// One frame per pulse, ready exposure + readout after it; 4 x 3 RGB.
class PulsedCamera : public hal::Camera
{
public:
	static constexpr int kBuffers = 8; // LoopConfig::queueDepth up to kMaxQueueDepth needs queueDepth + 3
	PulsedCamera(PulseBoard &b, uint32_t index, int64_t offsetNs) : board_(b), index_(index), offsetNs_(offsetNs) {}
	int64_t exposureNs = 8'000'000, readoutNs = 4'000'000;
	const char *name() const override { return "pulsed"; }
	hal::CameraState state() const override { return hal::CameraState::Streaming; }
	Status configure(const hal::CameraConfig &) override { return Status::ok(); }
	Status start() override { return Status::ok(); }
	Status stop() override { return Status::ok(); }
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override
	{
		uint64_t seq = 0;
		int64_t t = 0;
		if (!board_.waitAfter(seen_, timeoutNs, seq, t))
			return Status::error(-EAGAIN, "no frame");
		seen_ = seq;
		int b = 0;
		while (b < kBuffers && lent_[size_t(b)])
			++b;
		if (b == kBuffers) {
			dropped++;
			return Status::error(-EAGAIN, "every buffer is lent: frame lost");
		}
		common::sleepUntilMonotonicNs(t + offsetNs_ + exposureNs + readoutNs);
		lent_[size_t(b)] = true;
		out = {};
		out.data = pixels_[size_t(b)].data();
		out.bytes = pixels_[size_t(b)].size();
		out.width = 4;
		out.height = 3;
		out.stride = 12;
		out.camera = index_;
		out.bufferIndex = uint32_t(b);
		out.sequence = seq;
		out.exposureMidNs = t + offsetNs_ + exposureNs / 2;
		out.dequeueNs = common::monotonicNs();
		return Status::ok();
	}
	Status release(const hal::FrameBuffer &f) override
	{
		if (f.bufferIndex >= kBuffers || !lent_[f.bufferIndex])
			return Status::error(-EINVAL, "not lent");
		lent_[f.bufferIndex] = false;
		return Status::ok();
	}
	int lentCount() const
	{
		int n = 0;
		for (bool l : lent_)
			n += l;
		return n;
	}
	uint64_t dropped = 0;

private:
	PulseBoard &board_;
	uint32_t index_;
	int64_t offsetNs_;
	uint64_t seen_ = 0;
	std::array<bool, kBuffers> lent_{};
	std::array<std::array<uint8_t, 36>, kBuffers> pixels_{};
};

// Takes costNs of wall time per frame set (a sleep: the other threads keep
// the cores).
class TimedProcessor : public FrameProcessor
{
public:
	int64_t costNs = 20'000'000;
	Status process(const FrameInput &in, hal::PoseMessage &out, StageTimes &times) override
	{
		const int64_t t0 = common::monotonicNs();
		common::sleepUntilMonotonicNs(t0 + costNs);
		times.evidenceNs = common::monotonicNs() - t0;
		out.status = hal::kPoseTracking;
		lastExposureNs = in.exposureNs;
		lastTriggerNs = in.triggerNs;
		return Status::ok();
	}
	int64_t lastExposureNs = 0, lastTriggerNs = 0;
};

} // namespace pirouette::firmware::test
