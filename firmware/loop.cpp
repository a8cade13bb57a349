// SPDX-License-Identifier: Apache-2.0
#include "loop.h"

#include <algorithm>

#include "pirouette/common/log.h"

namespace pirouette::firmware {

Status FrameLoop::init(hal::Trigger &trigger, hal::Camera *const *cameras, int cameraCount, hal::Clock &clock,
		       hal::Clock &perfClock, FrameProcessor &processor, hal::PoseSink *const *sinks, int sinkCount,
		       const LoopConfig &config)
{
	if (cameraCount < 1 || cameraCount > kMaxCameras)
		return Status::error(-EINVAL, "frame loop: camera count outside 1..kMaxCameras");
	if (sinkCount < 0 || sinkCount > kMaxSinks)
		return Status::error(-EINVAL, "frame loop: sink count outside 0..kMaxSinks");
	if (Status s = assembler_.init(trigger, cameras, uint32_t(cameraCount), clock, config.frameSet); !s)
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
	lastEdgeNs_ = clock.nowNs();
	triggerLost_ = false;
	return Status::ok();
}

int64_t FrameLoop::noTriggerForNs() const { return clock_ ? clock_->nowNs() - lastEdgeNs_ : 0; }

void FrameLoop::noteEdge(int64_t edgeNs)
{
	if (triggerLost_) {
		const int64_t gap = edgeNs - lastEdgeNs_;
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, gap);
		PLOG(Loop, Warn, "trigger is back after %.1f s without an edge", double(gap) * 1e-9);
		triggerLost_ = false;
	}
	lastEdgeNs_ = edgeNs;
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
	const int64_t silent = clock_->nowNs() - lastEdgeNs_;
	if (triggerLost_)
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, silent);
	else if (silent >= config_.triggerLossNs) {
		triggerLost_ = true;
		counters_.triggerOutages++;
		counters_.longestOutageNs = std::max(counters_.longestOutageNs, silent);
		PLOG(Loop, Warn, "no trigger for %.1f s (%s)", double(silent) * 1e-9, s.message());
	}
}

Status FrameLoop::runOnce()
{
	const int64_t waitStart = clock_->nowNs();
	const int64_t t0 = perf_->nowNs();
	Status s = assembler_.next(set_);
	const int64_t t1 = perf_->nowNs();
	counters_.stage[size_t(Stage::Acquire)].add(t1 - t0, kStageBudgets[size_t(Stage::Acquire)].budgetNs);
	if (!s) {
		// -EAGAIN: no edge within the timeout (normal while idle);
		// -ENODATA: the end of a replayed recording.
		if (s.code() != -ENODATA)
			noteNoEdge(s, waitStart);
		return s;
	}
	noteEdge(set_.triggerNs);
	if (set_.partial)
		counters_.partialSets++;

	FrameInput in;
	in.triggerSeq = set_.triggerSeq;
	in.exposureNs = set_.triggerNs;
	in.cameraCount = cameraCount_;
	in.presentMask = set_.presentMask;
	in.partial = set_.partial;
	for (int c = 0; c < cameraCount_; ++c) {
		if (!set_.has(uint32_t(c)))
			continue;
		const hal::FrameBuffer &f = set_.frames[size_t(c)];
		if (f.format != hal::PixelFormat::Rgb24 && f.format != hal::PixelFormat::Bgr24)
			continue; // the evidence stage takes 3-channel colour
		FrameImage &im = in.images[size_t(c)];
		im.data = f.data;
		im.width = int(f.width);
		im.height = int(f.height);
		im.stride = int(f.stride);
	}

	hal::PoseMessage pose{};
	StageTimes times{};
	const int64_t t2 = perf_->nowNs();
	Status ps = processor_->process(in, pose, times);
	if (!ps) {
		counters_.processErrors++;
		pose.status |= hal::kPoseLost;
		PLOG(Loop, Warn, "frame %llu: processing failed: %s", (unsigned long long)in.triggerSeq, ps.message());
	}
	(void)assembler_.release(set_);
	counters_.stage[size_t(Stage::Predict)].add(times.predictNs, kStageBudgets[size_t(Stage::Predict)].budgetNs);
	counters_.stage[size_t(Stage::Evidence)].add(times.evidenceNs, kStageBudgets[size_t(Stage::Evidence)].budgetNs);
	counters_.stage[size_t(Stage::Update)].add(times.updateNs, kStageBudgets[size_t(Stage::Update)].budgetNs);

	pose.frameSeq = in.triggerSeq;
	pose.exposureMidNs = in.exposureNs;
	pose.camerasTotal = uint8_t(cameraCount_);
	pose.camerasUsed = uint8_t(__builtin_popcount(in.presentMask));
	if (in.partial)
		pose.status |= hal::kPosePartialFrameSet;
	const int64_t t3 = perf_->nowNs();
	if (t3 - t2 > kFrameBudgetNs) {
		pose.status |= hal::kPoseDeadlineMiss;
		counters_.deadlineMisses++;
	}
	pose.publishNs = clock_->nowNs();
	for (int i = 0; i < sinkCount_; ++i)
		if (!sinks_[size_t(i)]->publish(pose))
			counters_.sinkErrors++;
	const int64_t t4 = perf_->nowNs();
	counters_.stage[size_t(Stage::Publish)].add(t4 - t3, kStageBudgets[size_t(Stage::Publish)].budgetNs);
	counters_.frame.add(t4 - t2, kFrameBudgetNs);
	counters_.frames++;
	last_ = pose;
	return Status::ok();
}

void LoopRunner::start(FrameLoop &loop)
{
	stop();
	stop_.store(false);
	running_.store(true);
	thread_ = std::thread([this, &loop] {
		while (!stop_.load()) {
			const Status s = loop.runOnce();
			if (s.code() == -ENODATA)
				break;
		}
		running_.store(false);
	});
}

void LoopRunner::join()
{
	if (thread_.joinable())
		thread_.join();
}

void LoopRunner::stop()
{
	stop_.store(true);
	join();
}

} // namespace pirouette::firmware
