// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pirouette/v4l2/io.h"

namespace pirouette::v4l2::test {

// A fake V4L2 capture device at the system-call boundary: implements the
// ioctls V4l2Camera uses, with the kernel's semantics where they matter
// (drivers adjust formats instead of refusing, DQBUF on an empty queue is
// EAGAIN in non-blocking mode, STREAMOFF returns all buffers), plus fault
// injection (unplug, one-shot errnos, sequence gaps, error-flagged buffers).
class FakeV4l2Device : public V4l2Io
{
public:
	struct Control {
		std::string name;
		int32_t value = 0;
		int32_t min = 0, max = 1;
	};

	FakeV4l2Device();

	// -- configuration of the fake hardware
	std::vector<std::string> paths{ "/dev/video0" };
	std::vector<uint32_t> formats; // fourccs offered
	std::vector<std::pair<uint32_t, uint32_t>> sizes;
	bool hasTimePerFrame = true;
	bool hasStreaming = true;
	bool timestampSoe = false; // else end-of-frame
	bool monotonic = true;
	uint32_t maxBuffers = 6;
	std::map<uint32_t, Control> controls; // by id
	int64_t frameIntervalNs = 33'333'000; // V4L2 timestamps are timevals: whole us
	int64_t nextTimestampNs = 1'000'000'000;
	// poll() fills one queued buffer when streaming and nothing is ready.
	bool autoProduce = true;

	// -- fault injection
	bool unplugged = false; // every call -> ENODEV (open -> ENOENT)
	void failNext(unsigned long request, int err, int count = 1) { failures_[request] = { err, count }; }
	uint32_t skipSequence = 0;    // next produced frame jumps the sequence by this
	bool nextBufferError = false; // next produced buffer gets V4L2_BUF_FLAG_ERROR

	// -- what the backend did
	int openCount = 0;
	int openFds = 0;
	int mapped = 0;
	bool streaming = false;
	uint32_t fmtFourcc = 0, fmtWidth = 0, fmtHeight = 0;
	uint32_t intervalNum = 1, intervalDen = 30;
	uint32_t bufferCount() const { return static_cast<uint32_t>(buffers_.size()); }
	size_t queued() const { return queued_.size(); }
	size_t done() const { return done_.size(); }

	// Fills the oldest queued buffer (a frame arrives). False if none queued.
	bool produce();

	int open(const char *path, int flags) override;
	int close(int fd) override;
	int ioctl(int fd, unsigned long request, void *arg) override;
	void *mmap(size_t length, int fd, off_t offset) override;
	int munmap(void *addr, size_t length) override;
	int poll(int fd, short events, int64_t timeoutNs) override;

private:
	struct Buf {
		std::vector<uint8_t> mem;
		uint32_t bytesused = 0;
		uint32_t sequence = 0;
		int64_t timestampNs = 0;
		bool error = false;
		bool queued = false;
	};
	int doIoctl(unsigned long request, void *arg);
	void setFormat(void *arg);

	std::map<unsigned long, std::pair<int, int>> failures_;
	std::vector<Buf> buffers_;
	std::vector<std::vector<uint8_t>> zombies_;
	// Vectors with reserved capacity (not deques) so the fake itself never
	// allocates while streaming: the no-allocation tripwire test relies on it.
	std::vector<uint32_t> queued_;
	std::vector<uint32_t> done_;
	uint32_t sequence_ = 0;
	uint32_t bytesPerLine_ = 0, sizeImage_ = 0;
	int nextFd_ = 10;
};

} // namespace pirouette::v4l2::test
