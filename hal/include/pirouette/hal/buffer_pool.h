// SPDX-License-Identifier: Apache-2.0
#pragma once

// The buffers of a camera that lends its own memory (the virtual backends
// hal/replay and hal/sim, the firmware's YUYV -> RGB adapter): allocated at
// configure(), then each one Free, Queued (filled, waiting to be dequeued)
// or Lent (dequeued, until release()). Nothing allocates after allocate().

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pirouette/hal/camera.h"

namespace pirouette::hal {

class BufferPool
{
public:
	enum class Use : uint8_t { Free, Queued, Lent };

	// count buffers of `bytes` each, zeroed, all Free (configure time: allocates).
	void allocate(uint32_t count, size_t bytes)
	{
		pixels_.assign(count, std::vector<uint8_t>(bytes, 0));
		use_.assign(count, Use::Free);
	}
	int size() const { return static_cast<int>(use_.size()); }
	size_t bytes() const { return pixels_.empty() ? 0 : pixels_.front().size(); }
	uint8_t *data(int i) { return pixels_[static_cast<size_t>(i)].data(); }
	Use use(int i) const { return use_[static_cast<size_t>(i)]; }
	void setUse(int i, Use u) { use_[static_cast<size_t>(i)] = u; }
	// The first Free buffer, -1 when every one is Queued or Lent.
	int firstFree() const
	{
		for (size_t i = 0; i < use_.size(); ++i)
			if (use_[i] == Use::Free)
				return static_cast<int>(i);
		return -1;
	}
	// Lent -> Free; -EINVAL for a buffer index that is not lent out.
	Status release(const FrameBuffer &frame)
	{
		if (frame.bufferIndex >= use_.size() || use_[frame.bufferIndex] != Use::Lent)
			return Status::error(-EINVAL, "camera: release of a buffer not lent out");
		use_[frame.bufferIndex] = Use::Free;
		return Status::ok();
	}
	// Every buffer back (stop, start).
	void freeAll()
	{
		for (Use &u : use_)
			u = Use::Free;
	}

private:
	std::vector<std::vector<uint8_t>> pixels_;
	std::vector<Use> use_;
};

} // namespace pirouette::hal
