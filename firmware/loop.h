// SPDX-License-Identifier: Apache-2.0
#pragma once

// The firmware frame loop: acquire a frame set (trigger + N cameras, with a
// timeout) -> process it (evidence + tracker, see loop_pipeline.h) -> publish
// the pose to every sink. Pure steps plus a runner: FrameLoop::runOnce() does
// one frame synchronously (tests, offline tracking, the simulator, which
// advances virtual time inside the HAL calls); LoopRunner runs it on its own
// thread in production. Everything is allocated in init(); runOnce() does not
// allocate (given backends and a processor that do not).
//
// Time: `clock` is the rig's time base (timestamps in messages); `perfClock`
// measures how long the stages take (CLOCK_MONOTONIC on the box; in the
// simulator virtual time does not move while we compute, so the two differ).

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "pirouette/common/status.h"
#include "pirouette/frameset/assembler.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
#include "pirouette/hal/trigger.h"

namespace pirouette::firmware {

inline constexpr int kMaxCameras = int(frameset::kMaxCameras);
inline constexpr int kMaxSinks = 4;

enum class Stage : uint8_t { Acquire, Predict, Evidence, Update, Publish, Count };

struct StageBudget {
	Stage stage;
	const char *name;
	int64_t budgetNs;
};

// The per-stage time budgets, in one table (30 fps rig: 33.3 ms per frame;
// the evidence and tracker budgets are the targets of docs/evidence.md and
// docs/results.md on one Cortex-A72-class core). A stage over its budget is
// counted, never silently absorbed.
inline constexpr std::array<StageBudget, size_t(Stage::Count)> kStageBudgets{ {
	{ Stage::Acquire, "acquire", 20'000'000 },   // waiting for the set: bounded by the set timeout
	{ Stage::Predict, "predict", 1'500'000 },    // propagation + candidate appearances
	{ Stage::Evidence, "evidence", 10'000'000 }, // silhouettes + voxels + blob fit (p99 goal)
	{ Stage::Update, "update", 2'000'000 },      // likelihood + resampling (500 particles)
	{ Stage::Publish, "publish", 500'000 },      // sinks never block
} };
inline constexpr int64_t kFrameBudgetNs = 33'333'333; // processing (all but acquire) per frame

// Preallocated perf counter of one stage (PX4-style): elapsed last/max/total,
// count, and how often it went over budget.
struct PerfCounter {
	uint64_t count = 0;
	uint64_t overBudget = 0;
	int64_t lastNs = 0;
	int64_t maxNs = 0;
	int64_t totalNs = 0;
	void add(int64_t ns, int64_t budgetNs)
	{
		count++;
		lastNs = ns;
		totalNs += ns;
		if (ns > maxNs)
			maxNs = ns;
		if (budgetNs > 0 && ns > budgetNs)
			overBudget++;
	}
	double meanNs() const { return count ? double(totalNs) / double(count) : 0.0; }
};

struct LoopCounters {
	std::array<PerfCounter, size_t(Stage::Count)> stage{};
	PerfCounter frame; // processing time per frame (predict .. publish)
	uint64_t frames = 0;
	uint64_t deadlineMisses = 0; // frames whose processing exceeded kFrameBudgetNs
	uint64_t edgeTimeouts = 0;
	uint64_t triggerErrors = 0;  // waitEdge failures other than a timeout (line lost, ...)
	uint64_t triggerOutages = 0; // times the trigger stayed silent for LoopConfig::triggerLossNs
	int64_t longestOutageNs = 0; // longest time without an edge (ended outages and the current one)
	uint64_t partialSets = 0;
	uint64_t processErrors = 0;
	uint64_t sinkErrors = 0;
};

// What the processor sees of one frame set: one RGB image per camera
// (data == nullptr when the camera is missing from the set).
struct FrameImage {
	const uint8_t *data = nullptr;
	int width = 0, height = 0, stride = 0;
};
struct FrameInput {
	uint64_t triggerSeq = 0;
	int64_t exposureNs = 0; // trigger edge time (Clock base)
	int cameraCount = 0;
	uint32_t presentMask = 0;
	bool partial = false;
	std::array<FrameImage, kMaxCameras> images{};
};

// Per-stage timings a processor reports back (ns, measured with perfClock).
struct StageTimes {
	int64_t predictNs = 0, evidenceNs = 0, updateNs = 0;
};

// The pure processing step: one frame set in, one pose out. Implemented by
// TrackingPipeline (loop_pipeline.h); tests substitute their own.
class FrameProcessor
{
public:
	virtual ~FrameProcessor() = default;
	virtual Status process(const FrameInput &in, hal::PoseMessage &out, StageTimes &times) = 0;
};

struct LoopConfig {
	frameset::FrameSetOptions frameSet{};
	// No edge for this long: "no trigger for N s" (logged once, counted as an
	// outage; the end of the outage is logged with its length).
	int64_t triggerLossNs = 1'000'000'000;
};

class FrameLoop
{
public:
	// cameras / sinks: arrays of pointers (not owned); backends already
	// configured and started by the composition root.
	Status init(hal::Trigger &trigger, hal::Camera *const *cameras, int cameraCount, hal::Clock &clock,
		    hal::Clock &perfClock, FrameProcessor &processor, hal::PoseSink *const *sinks, int sinkCount,
		    const LoopConfig &config = {});

	// One frame: -EAGAIN when no trigger edge came within the timeout,
	// -ENODATA at the end of a replayed recording, another error when the
	// trigger failed (counted; the call then takes at least the edge timeout
	// on the clock, so no trigger backend can make a caller spin), otherwise
	// ok (also when processing failed: that is counted and the pose is marked
	// lost).
	Status runOnce();

	// Trigger loss: true while no edge came for LoopConfig::triggerLossNs.
	bool triggerLost() const { return triggerLost_; }
	// Time since the last edge (or since init()), Clock time base.
	int64_t noTriggerForNs() const;

	const LoopCounters &counters() const { return counters_; }
	const frameset::FrameSetStats &frameSetStats() const { return assembler_.stats(); }
	const hal::PoseMessage &lastPose() const { return last_; }

private:
	frameset::FrameSetAssembler assembler_;
	frameset::FrameSet set_{};
	hal::Clock *clock_ = nullptr;
	hal::Clock *perf_ = nullptr;
	FrameProcessor *processor_ = nullptr;
	std::array<hal::PoseSink *, kMaxSinks> sinks_{};
	int sinkCount_ = 0;
	int cameraCount_ = 0;
	LoopCounters counters_{};
	hal::PoseMessage last_{};
	LoopConfig config_{};
	int64_t lastEdgeNs_ = 0;
	bool triggerLost_ = false;

	void noteEdge(int64_t edgeNs);
	void noteNoEdge(const Status &s, int64_t waitStartNs);
};

// Production runner: FrameLoop::runOnce() on its own thread until stop().
class LoopRunner
{
public:
	~LoopRunner() { stop(); }
	void start(FrameLoop &loop);
	void stop();
	bool running() const { return running_.load(); }
	// Ends by itself at the end of a recording (runOnce() == -ENODATA).
	void join();

private:
	std::thread thread_;
	std::atomic<bool> running_{ false };
	std::atomic<bool> stop_{ false };
};

} // namespace pirouette::firmware
