// SPDX-License-Identifier: Apache-2.0
#pragma once

// The firmware frame loop: acquire a frame set (trigger + N cameras, with a
// timeout) -> process it (evidence + tracker, see loop_pipeline.h) -> publish
// the pose to every sink. Pure steps plus two ways to run them:
//  - FrameLoop::runOnce() does one frame synchronously: acquire, process,
//    release (tests, offline tracking, the simulator and replay, which
//    advance virtual time inside the HAL calls, so runs are deterministic);
//  - LoopRunner (production, the linux board) runs the steps on three
//    threads: the trigger keeps its cadence on its own thread, acquisition of
//    set N+1 overlaps processing of set N, and a bounded queue between them
//    applies the overrun policy (see LoopRunner).
// Everything is allocated in init(); the steps do not allocate (given
// backends and a processor that do not).
//
// Time: `clock` is the rig's time base (timestamps in messages); `perfClock`
// measures how long the stages take (CLOCK_MONOTONIC on the box; in the
// simulator virtual time does not move while we compute, so the two differ).

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "pirouette/common/status.h"
#include "pirouette/frameset/assembler.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
#include "pirouette/hal/trigger.h"

#include "loop_queue.h"
#include "pacer.h"
#include "realtime.h"
#include "stage_histogram.h"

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
// Default processing deadline (all but acquire) per frame; the run sets
// LoopConfig::frameBudgetNs from tracker.deadline_ms.
inline constexpr int64_t kFrameBudgetNs = 33'333'333;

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
	uint64_t sets = 0;                       // frame sets acquired
	int64_t firstEdgeNs = 0, lastEdgeNs = 0; // of the acquired sets (Clock)
	uint64_t droppedSets = 0;                // LoopRunner: waiting sets replaced by a newer one (overrun policy)
	uint64_t deadlineMisses = 0;             // frames whose processing exceeded LoopConfig::frameBudgetNs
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
	int64_t triggerNs = 0;  // trigger edge time (Clock base)
	int64_t exposureNs = 0; // the set's mid-exposure: mean of its frames' stamps (Clock base)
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

// Per-frame sample series kept for the report's median / p99 (the stages of
// kStageBudgets, then these).
enum class Series : uint8_t {
	Acquire,
	Predict,
	Evidence,
	Update,
	Publish,
	Frame,            // processing, predict .. publish (perf clock)
	TriggerToSet,     // edge -> set complete (Clock)
	QueueWait,        // set complete -> processing starts (Clock; LoopRunner: time in the queue)
	TriggerToPublish, // edge -> pose handed to the sinks (Clock)
	Count
};
const char *seriesName(Series s);

struct LoopConfig {
	frameset::FrameSetOptions frameSet{};
	// No edge for this long: "no trigger for N s" (logged once, counted as an
	// outage; the end of the outage is logged with its length).
	int64_t triggerLossNs = 1'000'000'000;
	int64_t frameBudgetNs = kFrameBudgetNs; // the one processing deadline
	// LoopRunner: frame sets that may wait for processing (1..kMaxQueueDepth).
	// Cameras need queueDepth + 3 buffers (waiting, processing, being
	// assembled, one in the driver).
	int queueDepth = 1;
	size_t samples = 1u << 14; // per series, a ring once full (~9 min at 30 Hz)
};

inline constexpr int kMaxQueueDepth = 4;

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

	// The steps runOnce() is made of, for LoopRunner's threads: acquire() and
	// release() on one thread (the cameras'), process() on another.
	Status acquire(frameset::FrameSet &set);
	void process(const frameset::FrameSet &set);
	Status release(frameset::FrameSet &set) { return assembler_.release(set); }

	// Paced output (virtual-clock boards, `pirouette firmware --realtime`):
	// process() holds each pose until pacer->pace(trigger edge time) returns,
	// right before the sinks, so poses leave at the rig's frame rate in real
	// time. The wait is not processing time (not in `frame`, `publish` or the
	// deadline). nullptr (default): publish at once. Set before running.
	void setPacer(Pacer *pacer) { pacer_ = pacer; }

	// Trigger loss: true while no edge came for LoopConfig::triggerLossNs.
	bool triggerLost() const { return triggerLost_.load(std::memory_order_relaxed); }
	// Time since the last edge (or since init()), Clock time base.
	int64_t noTriggerForNs() const;
	// Frames processed so far; safe to read from any thread.
	uint64_t framesDone() const { return framesDone_.load(std::memory_order_relaxed); }

	// Read these when the loop is not running on other threads.
	const LoopCounters &counters() const { return counters_; }
	LoopCounters &counters() { return counters_; }
	const frameset::FrameSetStats &frameSetStats() const { return assembler_.stats(); }
	const hal::PoseMessage &lastPose() const { return last_; }
	// The samples of one series in no particular order (at most
	// LoopConfig::samples, the latest).
	const std::vector<int64_t> &samples(Series s) const { return samples_[size_t(s)].v; }
	// Over the whole run, not only the latest samples: how many were added
	// and the largest (0 when none).
	uint64_t sampleTotal(Series s) const { return samples_[size_t(s)].total; }
	int64_t sampleMax(Series s) const { return samples_[size_t(s)].max; }
	const LoopConfig &config() const { return config_; }
	hal::Clock &clock() const { return *clock_; }
	// The stage times for the 1 Hz status (p50 / p99 per period): the
	// stages of kStageBudgets, then the frame (predict .. publish). Safe to
	// read from any thread while the loop runs.
	static constexpr int kHistograms = int(Stage::Count) + 1;
	const StageHistogram &stageHistogram(int i) const { return histograms_[size_t(i)]; }

private:
	struct SampleRing {
		std::vector<int64_t> v;
		size_t next = 0, cap = 0;
		uint64_t total = 0;
		int64_t max = 0;
		void add(int64_t x)
		{
			max = total++ ? std::max(max, x) : x;
			if (v.size() < cap)
				v.push_back(x); // reserved in init()
			else if (cap)
				v[next++ % cap] = x;
		}
	};
	void noteEdge(int64_t edgeNs);
	void noteNoEdge(const Status &s, int64_t waitStartNs);
	void addStage(Stage st, int64_t ns);

	frameset::FrameSetAssembler assembler_;
	frameset::FrameSet set_{};
	hal::Clock *clock_ = nullptr;
	hal::Clock *perf_ = nullptr;
	FrameProcessor *processor_ = nullptr;
	Pacer *pacer_ = nullptr;
	std::array<hal::PoseSink *, kMaxSinks> sinks_{};
	int sinkCount_ = 0;
	int cameraCount_ = 0;
	LoopCounters counters_{};
	hal::PoseMessage last_{};
	LoopConfig config_{};
	std::atomic<int64_t> lastEdgeNs_{ 0 };
	std::atomic<bool> triggerLost_{ false };
	std::atomic<uint64_t> framesDone_{ 0 };
	std::array<SampleRing, size_t(Series::Count)> samples_{};
	std::array<StageHistogram, size_t(kHistograms)> histograms_{};
};

// What LoopRunner counts besides the loop's own counters.
struct RunnerCounters {
	uint64_t edges = 0;         // edges the trigger thread got
	uint64_t edgeOverruns = 0;  // edges the acquisition thread had not taken when newer ones came
	uint64_t triggerErrors = 0; // trigger-thread waitEdge failures other than a timeout
	uint64_t leftAtStop = 0;    // sets still waiting when the run stopped (released unprocessed)
	int64_t firstEdgeNs = 0, lastEdgeNs = 0;
	double triggerRateHz() const
	{
		return edges > 1 && lastEdgeNs > firstEdgeNs
			       ? double(edges - 1) * 1e9 / double(lastEdgeNs - firstEdgeNs)
			       : 0.0;
	}
};

// Production runner: three threads over one FrameLoop.
//  - trigger: Trigger::waitEdge() in a loop (in output mode that drives the
//    pulse at t0 + k * period with absolute sleeps on the Clock), so the
//    cadence does not depend on processing; edges go to the acquisition
//    thread through a small queue (an edge not taken before 8 newer ones is
//    counted as an overrun);
//  - acquisition: gathers each edge's frames (FrameSetAssembler over the edge
//    queue) and hands the set to processing; releases sets that come back;
//  - processing: process() + publish, then the set goes back.
// Overrun policy: LoopConfig::queueDepth sets wait; when a new set finds the
// queue full, the oldest waiting set is dropped (its frames released at
// once) and counted in LoopCounters::droppedSets, so processing always gets
// the newest set and the latency stays bounded; trigger slots are never
// skipped for it. The loop's trigger must be the EdgeQueue passed to
// FrameLoop::init() (edgeSource()); the real trigger goes to start().
// Backends must be on CLOCK_MONOTONIC (the waits are steady-clock timeouts)
// and take the trigger and the cameras being used from two threads (the GPIO
// trigger and the V4L2 cameras share no state).
class LoopRunner
{
public:
	~LoopRunner() { stop(); }
	hal::Trigger &edgeSource() { return edges_; }
	// rt (optional, must outlive the run): each thread applies its
	// priority / CPU / stack pre-faulting first and reports to rtReport.
	Status start(FrameLoop &loop, hal::Trigger &trigger, const RealtimeSettings *rt = nullptr,
		     RealtimeReport *rtReport = nullptr);
	void stop();
	bool running() const { return running_.load(); }
	const RunnerCounters &counters() const { return counters_; }

private:
	// The trigger as the acquisition thread sees it: edges from the trigger thread.
	class EdgeQueue final : public hal::Trigger
	{
	public:
		BoundedQueue<hal::TriggerEdge, 8> q;
		Status configure(const hal::TriggerConfig &) override { return Status::ok(); }
		Status start() override { return Status::ok(); }
		Status stop() override { return Status::ok(); }
		Status waitEdge(hal::TriggerEdge &out, int64_t timeoutNs) override;
	};
	void setup(const char *name, const ThreadRealtime &t);
	void triggerThread(hal::Trigger &trigger);
	void acquireThread();
	void processThread();

	FrameLoop *loop_ = nullptr;
	EdgeQueue edges_;
	BoundedQueue<frameset::FrameSet, kMaxQueueDepth> waiting_;
	BoundedQueue<frameset::FrameSet, kMaxQueueDepth + 2> done_;
	RunnerCounters counters_{};
	const RealtimeSettings *rt_ = nullptr;
	RealtimeReport *rtReport_ = nullptr;
	std::thread trigger_, acquire_, process_;
	std::atomic<bool> running_{ false };
	std::atomic<bool> stop_{ false };
};

} // namespace pirouette::firmware
