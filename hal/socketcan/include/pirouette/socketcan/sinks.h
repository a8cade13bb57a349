// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>
#include <cstdint>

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
class SocketCanSink final : public hal::PoseSink
{
public:
	SocketCanSink(CanIo &io, hal::Clock &clock, const CanSinkOptions &options);
	~SocketCanSink() override;
	const char *name() const override { return "socketcan"; }
	Status open();
	void close();
	Status publish(const hal::PoseMessage &pose) override;
	// The 1 Hz health frame (PIR_STATUS), through the same ring.
	Status publishStatus(const hal::StatusRecord &r);
	Status service();
	CanSinkState state() const { return state_; }
	const CanSinkStats &stats() const { return stats_; }
	uint32_t queued() const { return count_; }

private:
	void push(const CanFrame &f);
	void readErrors();
	Status flush();
	void lostInterface();

	CanIo &io_;
	hal::Clock &clock_;
	CanSinkOptions options_;
	CanSinkState state_ = CanSinkState::Closed;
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
	char buf_[kFramesPerPose * 48] = {};
};

} // namespace pirouette::socketcan
