// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>
#include <cstdint>

#include "pirouette/common/status.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"

namespace pirouette::frameset {

inline constexpr uint32_t kMaxCameras = 8;

// One trigger edge's frames. frames[i] is valid when bit i of presentMask is
// set; the frames are lent by the cameras until FrameSetAssembler::release().
struct FrameSet {
	uint64_t triggerSeq = 0;
	int64_t triggerNs = 0;  // edge time, Clock time base
	int64_t completeNs = 0; // when assembly finished
	uint32_t cameraCount = 0;
	uint32_t presentMask = 0;
	bool partial = false; // one or more cameras missing (timeout or error)
	std::array<hal::FrameBuffer, kMaxCameras> frames{};

	bool has(uint32_t camera) const { return (presentMask >> camera) & 1u; }
	uint32_t presentCount() const { return static_cast<uint32_t>(__builtin_popcount(presentMask)); }
};

struct FrameSetOptions {
	int64_t edgeTimeoutNs = 100'000'000; // waitEdge() timeout
	// How long after the edge a set may take to complete; then it goes out
	// partial. Must cover exposure + readout + transfer of the slowest camera.
	int64_t setTimeoutNs = 50'000'000;
	// Matching by time: a frame belongs to an edge when its mid-exposure lies in
	// [edge - earlyNs, edge + lateNs]. Older frames are stale (from an earlier
	// edge, e.g. delivered after that set timed out) and are dropped; newer
	// ones are kept for the next set. Off: take whatever comes next.
	bool matchByTime = true;
	int64_t matchEarlyNs = 2'000'000;
	int64_t matchLateNs = 25'000'000;
	// Sets that may be out (lent, not yet released) at once: 1 for a loop
	// that processes each set before the next, more when processing overlaps
	// acquisition (each camera then needs as many buffers plus one).
	uint32_t maxOutstanding = 1;
};

struct FrameSetStats {
	uint64_t sets = 0;
	uint64_t partialSets = 0;
	uint64_t edgeTimeouts = 0;
	uint64_t triggerGaps = 0;                    // edges missed by the trigger (seq jumps)
	uint64_t staleFrames = 0;                    // arrived after their set was closed
	uint64_t heldFrames = 0;                     // early frames kept for the next set
	std::array<uint64_t, kMaxCameras> missing{}; // per camera
	std::array<uint64_t, kMaxCameras> errors{};  // per camera: dequeue errors other than timeout
	std::array<uint64_t, kMaxCameras> stale{};   // per camera: frames that came after their set closed
};

// Gathers one frame per camera for each trigger edge. Single-threaded and
// allocation-free: everything is fixed arrays sized by kMaxCameras.
class FrameSetAssembler
{
public:
	// cameras: n pointers (not owned), n <= kMaxCameras.
	Status init(hal::Trigger &trigger, hal::Camera *const *cameras, uint32_t n, hal::Clock &clock,
		    const FrameSetOptions &options);
	// Waits for the next edge and its frames. -EAGAIN when no edge came in
	// edgeTimeoutNs; otherwise ok, with out.partial telling whether all
	// cameras delivered. -ENOBUFS when maxOutstanding sets are still out.
	Status next(FrameSet &out);
	// Gives every frame of the set back to its camera.
	Status release(FrameSet &set);
	const FrameSetStats &stats() const { return stats_; }

private:
	enum class Match { Take, Stale, Early };
	Match match(const hal::FrameBuffer &f, int64_t edgeNs) const;
	void gather(uint32_t camera, FrameSet &out, int64_t deadline);

	hal::Trigger *trigger_ = nullptr;
	std::array<hal::Camera *, kMaxCameras> cameras_{};
	uint32_t n_ = 0;
	hal::Clock *clock_ = nullptr;
	FrameSetOptions options_{};
	uint32_t outstanding_ = 0;
	bool haveSeq_ = false;
	uint64_t lastSeq_ = 0;
	// A frame that arrived too early for its set, one slot per camera.
	std::array<hal::FrameBuffer, kMaxCameras> held_{};
	uint32_t heldMask_ = 0;
	FrameSetStats stats_{};
};

} // namespace pirouette::frameset
