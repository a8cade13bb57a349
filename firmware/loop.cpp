// SPDX-License-Identifier: Apache-2.0
#include "loop.h"

#include <algorithm>
#include <cerrno>

#include "pirouette/common/log.h"

namespace pirouette::firmware {

const char *seriesName(Series s)
{
	switch (s) {
	case Series::Acquire:
	case Series::Predict:
	case Series::Evidence:
	case Series::Update:
	case Series::Publish:
		return kStageBudgets[size_t(s)].name;
	case Series::Frame:
		return "frame";
	case Series::TriggerToSet:
		return "edge->set";
	case Series::QueueWait:
		return "queued";
	case Series::TriggerToPublish:
		return "edge->pub";
	case Series::Count:
		break;
	}
	return "?";
}

Status FrameLoop::init(hal::Trigger &trigger, hal::Camera *const *cameras, int cameraCount, hal::Clock &clock,
		       hal::Clock &perfClock, FrameProcessor &processor, hal::PoseSink *const *sinks, int sinkCount,
		       const LoopConfig &config)
{
	if (cameraCount < 1 || cameraCount > kMaxCameras)
		return Status::error(-EINVAL, "frame loop: camera count outside 1..kMaxCameras");
	if (sinkCount < 0 || sinkCount > kMaxSinks)
		return Status::error(-EINVAL, "frame loop: sink count outside 0..kMaxSinks");
	if (config.queueDepth < 1 || config.queueDepth > kMaxQueueDepth)
		return Status::error(-EINVAL, "frame loop: queueDepth outside 1..kMaxQueueDepth");
	if (config.frameBudgetNs <= 0 || config.triggerLossNs <= 0)
		return Status::error(-EINVAL, "frame loop: frameBudgetNs and triggerLossNs must be > 0");
	frameset::FrameSetOptions fo = config.frameSet;
	// Waiting + processing + being assembled (LoopRunner); runOnce() has one out.
	fo.maxOutstanding = uint32_t(config.queueDepth) + 2;
	if (Status s = assembler_.init(trigger, cameras, uint32_t(cameraCount), clock, fo); !s)
		return s;
	clock_ = &clock;
	perf_ = &perfClock;
	processor_ = &processor;
	sinkCount_ = sinkCount;
	for (int i = 0; i < sinkCount; ++i)
		sinks_[size_t(i)] = sinks[i];
	cameraCount_ = cameraCount;
	counters_ = {};
	config_ = config;
	lastEdgeNs_.store(clock.nowNs());
	triggerLost_.store(false);
	framesDone_.store(0);
	for (SampleRing &r : samples_) {
		r.v.clear();
		r.v.reserve(config.samples);
		r.cap = config.samples;
		r.next = 0;
	}
	for (StageHistogram &h : histograms_)
		h.clear();
	return Status::ok();
}

int64_t FrameLoop::noTriggerForNs() const { return clock_ ? clock_->nowNs() - lastEdgeNs_.load() : 0; }

void FrameLoop::noteEdge(int64_t edgeNs)
{
	if (triggerLost_.load(std::memory_order_relaxed)) {
		const int64_t gap = edgeNs - lastEdgeNs_.load();
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, gap);
		PLOG(Loop, Warn, "trigger is back after %.1f s without an edge", double(gap) * 1e-9);
		triggerLost_.store(false);
	}
	lastEdgeNs_.store(edgeNs);
	if (counters_.sets == 0)
		counters_.firstEdgeNs = edgeNs;
	counters_.lastEdgeNs = edgeNs;
}

void FrameLoop::noteNoEdge(const Status &s, int64_t waitStartNs)
{
	if (s.code() == -EAGAIN)
		counters_.edgeTimeouts++;
	else
		counters_.triggerErrors++;
	const int64_t now = clock_->nowNs();
	if (s.code() != -EAGAIN && now - waitStartNs < config_.frameSet.edgeTimeoutNs) {
		// A trigger that fails at once is waited out like a timeout.
		clock_->sleepUntilNs(waitStartNs + config_.frameSet.edgeTimeoutNs);
	}
	const int64_t silent = clock_->nowNs() - lastEdgeNs_.load();
	if (triggerLost_.load(std::memory_order_relaxed))
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, silent);
	else if (silent >= config_.triggerLossNs) {
		triggerLost_.store(true);
		counters_.triggerOutages++;
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, silent);
		PLOG(Loop, Warn, "no trigger for %.1f s (%s)", double(silent) * 1e-9, s.message());
	}
}

void FrameLoop::addStage(Stage st, int64_t ns)
{
	counters_.stage[size_t(st)].add(ns, kStageBudgets[size_t(st)].budgetNs);
	samples_[size_t(st)].add(ns);
	histograms_[size_t(st)].add(ns);
}

Status FrameLoop::acquire(frameset::FrameSet &set)
{
	const int64_t waitStart = clock_->nowNs();
	const int64_t t0 = perf_->nowNs();
	Status s = assembler_.next(set);
	const int64_t t1 = perf_->nowNs();
	if (s.code() != -ENODATA) // the end of a recording is not a wait
		addStage(Stage::Acquire, t1 - t0);
	if (!s) {
		// -EAGAIN: no edge within the timeout (normal while idle);
		// -ENODATA: the end of a replayed recording.
		// -ENOBUFS: every set is out (LoopRunner: processing holds them).
		if (s.code() != -ENODATA && s.code() != -ENOBUFS)
			noteNoEdge(s, waitStart);
		return s;
	}
	noteEdge(set.triggerNs);
	counters_.sets++;
	if (set.partial)
		counters_.partialSets++;
	samples_[size_t(Series::TriggerToSet)].add(set.completeNs - set.triggerNs);
	return Status::ok();
}

void FrameLoop::process(const frameset::FrameSet &set)
{
	const int64_t startNs = clock_->nowNs();
	samples_[size_t(Series::QueueWait)].add(startNs - set.completeNs);
	FrameInput in;
	in.triggerSeq = set.triggerSeq;
	in.triggerNs = set.triggerNs;
	in.cameraCount = cameraCount_;
	in.presentMask = set.presentMask;
	in.partial = set.partial;
	// The set's mid-exposure: the mean of its frames' own stamps (as offsets
	// from the edge, so the sum cannot overflow); the edge when none came.
	int64_t offsetSum = 0;
	int present = 0;
	for (int c = 0; c < cameraCount_; ++c) {
		if (!set.has(uint32_t(c)))
			continue;
		const hal::FrameBuffer &f = set.frames[size_t(c)];
		offsetSum += f.exposureMidNs - set.triggerNs;
		present++;
		if (f.format != hal::PixelFormat::Rgb24 && f.format != hal::PixelFormat::Bgr24)
			continue; // the evidence stage takes 3-channel colour
		FrameImage &im = in.images[size_t(c)];
		im.data = f.data;
		im.width = int(f.width);
		im.height = int(f.height);
		im.stride = int(f.stride);
	}
	in.exposureNs = set.triggerNs + (present ? offsetSum / present : 0);

	hal::PoseMessage pose{};
	StageTimes times{};
	const int64_t t2 = perf_->nowNs();
	Status ps = processor_->process(in, pose, times);
	if (!ps) {
		counters_.processErrors++;
		pose.status |= hal::kPoseLost;
		PLOG(Loop, Warn, "frame %llu: processing failed: %s", (unsigned long long)in.triggerSeq, ps.message());
	}
	addStage(Stage::Predict, times.predictNs);
	addStage(Stage::Evidence, times.evidenceNs);
	addStage(Stage::Update, times.updateNs);

	pose.frameSeq = in.triggerSeq;
	pose.triggerNs = in.triggerNs;
	pose.exposureMidNs = in.exposureNs;
	pose.camerasTotal = uint8_t(cameraCount_);
	pose.camerasUsed = uint8_t(__builtin_popcount(in.presentMask));
	if (in.partial)
		pose.status |= hal::kPosePartialFrameSet;
	const int64_t t3 = perf_->nowNs();
	if (t3 - t2 > config_.frameBudgetNs) {
		pose.status |= hal::kPoseDeadlineMiss;
		counters_.deadlineMisses++;
	}
	int64_t pacedNs = 0;
	if (pacer_) {
		// Paced output: wait for the real time of this edge (not processing).
		pacer_->pace(in.triggerNs);
		pacedNs = perf_->nowNs() - t3;
	}
	pose.publishNs = clock_->nowNs();
	for (int i = 0; i < sinkCount_; ++i)
		if (!sinks_[size_t(i)]->publish(pose))
			counters_.sinkErrors++;
	const int64_t t4 = perf_->nowNs() - pacedNs;
	addStage(Stage::Publish, t4 - t3);
	counters_.frame.add(t4 - t2, config_.frameBudgetNs);
	samples_[size_t(Series::Frame)].add(t4 - t2);
	histograms_[size_t(Stage::Count)].add(t4 - t2);
	samples_[size_t(Series::TriggerToPublish)].add(pose.publishNs - pose.triggerNs);
	counters_.frames++;
	framesDone_.fetch_add(1, std::memory_order_relaxed);
	last_ = pose;
}

Status FrameLoop::runOnce()
{
	if (Status s = acquire(set_); !s)
		return s;
	process(set_);
	(void)assembler_.release(set_);
	return Status::ok();
}

// ---- LoopRunner ----

Status LoopRunner::EdgeQueue::waitEdge(hal::TriggerEdge &out, int64_t timeoutNs)
{
	if (!q.pop(out, std::max<int64_t>(timeoutNs, 0)))
		return Status::error(-EAGAIN, "no trigger edge before the timeout");
	return Status::ok();
}

Status LoopRunner::start(FrameLoop &loop, hal::Trigger &trigger, const RealtimeSettings *rt, RealtimeReport *rtReport)
{
	stop();
	rt_ = rt && rt->enabled && rtReport ? rt : nullptr;
	rtReport_ = rtReport;
	if (!waiting_.setCapacity(size_t(loop.config().queueDepth)))
		return Status::error(-EINVAL, "loop runner: queueDepth outside 1..kMaxQueueDepth");
	loop_ = &loop;
	counters_ = {};
	stop_.store(false);
	running_.store(true);
	// The threads are created here, before the run: nothing allocates after.
	trigger_ = std::thread([this, &trigger] {
		setup("trigger", rt_ ? rt_->trigger : ThreadRealtime{});
		triggerThread(trigger);
	});
	acquire_ = std::thread([this] {
		setup("acquire", rt_ ? rt_->acquire : ThreadRealtime{});
		acquireThread();
	});
	process_ = std::thread([this] {
		setup("process", rt_ ? rt_->process : ThreadRealtime{});
		processThread();
	});
	return Status::ok();
}

void LoopRunner::setup(const char *name, const ThreadRealtime &t)
{
	if (rt_)
		applyThreadRealtime(name, t, rt_->prefaultStackBytes, *rtReport_);
}

void LoopRunner::triggerThread(hal::Trigger &trigger)
{
	hal::Clock &clock = loop_->clock();
	const int64_t timeout = loop_->config().frameSet.edgeTimeoutNs;
	while (!stop_.load(std::memory_order_relaxed)) {
		hal::TriggerEdge e;
		const int64_t t0 = clock.nowNs();
		const Status s = trigger.waitEdge(e, timeout);
		if (s) {
			if (counters_.edges == 0)
				counters_.firstEdgeNs = e.timestampNs;
			counters_.lastEdgeNs = e.timestampNs;
			counters_.edges++;
			if (edges_.q.push(e, nullptr))
				counters_.edgeOverruns++;
		} else if (s.code() != -EAGAIN) {
			counters_.triggerErrors++;
			if (clock.nowNs() - t0 < timeout)
				clock.sleepUntilNs(t0 + timeout); // never spin on a failing trigger
		}
	}
}

void LoopRunner::acquireThread()
{
	FrameLoop &loop = *loop_;
	frameset::FrameSet set, back;
	while (!stop_.load(std::memory_order_relaxed)) {
		while (done_.tryPop(back))
			(void)loop.release(back);
		const Status s = loop.acquire(set);
		if (s.code() == -ENOBUFS) {
			// Every set is out (processing holds them): wait for one back.
			if (done_.pop(back, loop.config().frameSet.edgeTimeoutNs))
				(void)loop.release(back);
			continue;
		}
		if (!s)
			continue; // timeouts and trigger loss are counted by the loop
		if (waiting_.push(set, &back)) {
			loop.counters().droppedSets++;
			(void)loop.release(back);
		}
	}
}

void LoopRunner::processThread()
{
	FrameLoop &loop = *loop_;
	frameset::FrameSet set;
	while (!stop_.load(std::memory_order_relaxed)) {
		if (!waiting_.pop(set, 50'000'000))
			continue;
		loop.process(set);
		(void)done_.push(set, nullptr); // holds every set that can be out: never full
	}
}

void LoopRunner::stop()
{
	stop_.store(true);
	waiting_.wake();
	edges_.q.wake();
	if (trigger_.joinable())
		trigger_.join();
	if (acquire_.joinable())
		acquire_.join();
	if (process_.joinable())
		process_.join();
	if (loop_) {
		// The threads are gone: give back what is still out.
		frameset::FrameSet set;
		while (waiting_.tryPop(set)) {
			counters_.leftAtStop++;
			(void)loop_->release(set);
		}
		while (done_.tryPop(set))
			(void)loop_->release(set);
		hal::TriggerEdge e;
		while (edges_.q.tryPop(e)) {
		}
		loop_ = nullptr;
	}
	running_.store(false);
}

} // namespace pirouette::firmware
