// SPDX-License-Identifier: Apache-2.0
#pragma once

// A bounded single-producer single-consumer queue over a fixed array (no
// allocation after construction). The producer never blocks: push() on a full
// queue removes the oldest element and hands it back, so the producer decides
// what to do with it (release a frame set's buffers, count a drop). The
// consumer waits with a timeout. A mutex (held for a copy of one element) and a
// condition variable on CLOCK_MONOTONIC (steady_clock) do the hand-over.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>

namespace pirouette::firmware {

template<typename T, size_t Capacity>
class BoundedQueue
{
public:
	// 1..Capacity elements may wait; false otherwise.
	bool setCapacity(size_t n)
	{
		std::lock_guard<std::mutex> l(m_);
		if (n < 1 || n > Capacity || count_ > n)
			return false;
		cap_ = n;
		return true;
	}
	size_t capacity() const { return cap_; }

	// True when the queue was full and its oldest element went to *dropped.
	bool push(const T &v, T *dropped)
	{
		bool full = false;
		{
			std::lock_guard<std::mutex> l(m_);
			if (count_ == cap_) {
				full = true;
				if (dropped)
					*dropped = ring_[head_];
				head_ = (head_ + 1) % Capacity;
				--count_;
			}
			ring_[(head_ + count_) % Capacity] = v;
			++count_;
		}
		cv_.notify_one();
		return full;
	}

	bool tryPop(T &out)
	{
		std::lock_guard<std::mutex> l(m_);
		return popLocked(out);
	}

	// Waits up to timeoutNs (steady clock) for an element.
	bool pop(T &out, int64_t timeoutNs)
	{
		std::unique_lock<std::mutex> l(m_);
		if (count_ == 0)
			cv_.wait_for(l, std::chrono::nanoseconds(timeoutNs), [this] { return count_ > 0 || woken_; });
		woken_ = false;
		return popLocked(out);
	}

	// Makes a waiting pop() return now (stop).
	void wake()
	{
		{
			std::lock_guard<std::mutex> l(m_);
			woken_ = true;
		}
		cv_.notify_all();
	}

	size_t size() const
	{
		std::lock_guard<std::mutex> l(m_);
		return count_;
	}

private:
	bool popLocked(T &out)
	{
		if (count_ == 0)
			return false;
		out = ring_[head_];
		head_ = (head_ + 1) % Capacity;
		--count_;
		return true;
	}

	mutable std::mutex m_;
	std::condition_variable cv_;
	std::array<T, Capacity> ring_{};
	size_t head_ = 0, count_ = 0, cap_ = Capacity;
	bool woken_ = false;
};

} // namespace pirouette::firmware
