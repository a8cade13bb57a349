// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>

#include "pirouette/common/status.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
#include "pirouette/socketcan/can_io.h"
#include "pirouette/socketcan/encoder.h"

namespace pirouette::socketcan {

inline constexpr uint32_t kQueueFrames = 128; // ~4.9 poses

struct CanSinkOptions {
	char interface[16] = "can0";
	int64_t reopenIntervalNs = 1'000'000'000;
	// true: a lost interface is reopened only by reopen(), called from a
	// thread other than the frame loop's (the box's device retrier), so no
	// socket system call beyond write/read runs on the frame path; false:
	// service() reopens it every reopenIntervalNs itself.
	bool backgroundReopen = false;
};

struct CanSinkStats {
	uint64_t poses = 0;
	uint64_t framesSent = 0;
	uint64_t framesDropped = 0; // queue overflow (oldest dropped)
	uint64_t noBuffers = 0;     // ENOBUFS / EAGAIN from the kernel (queue kept)
	uint64_t busOff = 0;        // bus-off error frames
	uint64_t controllerErrors = 0;
	uint64_t restarts = 0; // controller restarted after bus-off
	uint64_t netDown = 0;  // ENETDOWN / ENODEV: interface gone, reopening
	uint64_t writeErrors = 0;
};

enum class CanSinkState : uint8_t { Closed, Open, BusOff, Recovering };

// Pose -> CAN frames on a SocketCAN interface. publish() encodes the pose
// into a bounded frame ring and writes as much as the kernel takes, never
// blocking; a full ring drops the oldest frames (fresh poses matter more)
// and counts. Call service() between poses to flush a backlog early.
// publish() and publishStatus() may come from two threads (the frame loop's
// and the 1 Hz status): the ring is guarded by a mutex held for the
// non-blocking writes only.
class SocketCanSink final : public hal::PoseSink
{
public:
	SocketCanSink(CanIo &io, hal::Clock &clock, const CanSinkOptions &options);
	~SocketCanSink() override;
	const char *name() const override { return "socketcan"; }
	Status open();
	// open(), or -- when the interface is not there -- Recovering, so the
	// box starts without it and reopen() brings it in later. ok either way
	// (up() tells which) unless the sink is not Closed.
	Status openOrRecover();
	// Recovering: one attempt to open the interface (any thread; with
	// backgroundReopen the only way back). ok when the sink is open after it.
	Status reopen();
	bool up() const
	{
		const CanSinkState s = state_.load(std::memory_order_acquire);
		return s == CanSinkState::Open || s == CanSinkState::BusOff;
	}
	void close();
	Status publish(const hal::PoseMessage &pose) override;
	// The 1 Hz health frame (PIR_STATUS), through the same ring.
	Status publishStatus(const hal::StatusRecord &r);
	Status service();
	CanSinkState state() const { return state_.load(std::memory_order_acquire); }
	// Read from another thread: the counts may be a frame old.
	const CanSinkStats &stats() const { return stats_; }
	uint32_t queued() const { return count_; }

private:
	void push(const CanFrame &f);
	void readErrors();
	Status flush();
	void lostInterface();
	Status serviceLocked();

	CanIo &io_;
	hal::Clock &clock_;
	CanSinkOptions options_;
	std::mutex mutex_; // ring_, fd_, the writes
	std::atomic<CanSinkState> state_{ CanSinkState::Closed };
	int fd_ = -1;
	int64_t nextReopenNs_ = 0;
	std::array<CanFrame, kQueueFrames> ring_{};
	uint32_t head_ = 0, count_ = 0;
	CanSinkStats stats_{};
};

// The same frames as a candump log ("(seconds.micros) can0 300#0102..."),
// replayable with canplayer, for boxes without a CAN interface. Writes to a
// file descriptor it owns (a file, or a FIFO opened non-blocking).
class CandumpSink final : public hal::PoseSink
{
public:
	CandumpSink(hal::Clock &clock, const char *interfaceName = "can0");
	~CandumpSink() override;
	const char *name() const override { return "candump"; }
	// Opens (creates/truncates) the log file.
	Status open(const char *path);
	// Or writes to an fd the caller owns (not closed).
	void attach(int fd);
	void close();
	Status publish(const hal::PoseMessage &pose) override;
	// The 1 Hz health frame (PIR_STATUS) as one line.
	Status publishStatus(const hal::StatusRecord &r);
	uint64_t droppedPoses() const { return dropped_; }

	// Formats one line, without newline; returns its length. buf >= 64 bytes.
	static int formatLine(char *buf, size_t size, int64_t timeNs, const char *ifname, const CanFrame &f);

private:
	hal::Clock &clock_;
	char ifname_[16] = {};
	int fd_ = -1;
	bool owned_ = false;
	uint64_t dropped_ = 0;
	uint64_t drops_ = 0; // frames not written, sent as the health byte
	std::mutex mutex_;   // poses and the status line from two threads
	char buf_[kFramesPerPose * 48] = {};
};

} // namespace pirouette::socketcan
