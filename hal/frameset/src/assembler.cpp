// SPDX-License-Identifier: Apache-2.0
#include "pirouette/frameset/assembler.h"

#include <cerrno>

#include "pirouette/common/log.h"

namespace pirouette::frameset {

Status FrameSetAssembler::init(hal::Trigger &trigger, hal::Camera *const *cameras, uint32_t n, hal::Clock &clock,
			       const FrameSetOptions &options)
{
	if (n == 0 || n > kMaxCameras) {
		PLOG(Camera, Error, "frameset: %u cameras, supported 1..%u", n, kMaxCameras);
		return Status::error(-EINVAL, "frameset: camera count outside 1..kMaxCameras");
	}
	for (uint32_t i = 0; i < n; ++i)
		if (!cameras[i])
			return Status::error(-EINVAL, "frameset: null camera");
	if (options.setTimeoutNs < 0 || options.edgeTimeoutNs < 0 || options.matchEarlyNs < 0 ||
	    options.matchLateNs < 0)
		return Status::error(-EINVAL, "frameset: negative timeout or window");
	if (options.maxOutstanding < 1)
		return Status::error(-EINVAL, "frameset: maxOutstanding must be >= 1");
	trigger_ = &trigger;
	clock_ = &clock;
	n_ = n;
	for (uint32_t i = 0; i < n; ++i)
		cameras_[i] = cameras[i];
	options_ = options;
	outstanding_ = 0;
	haveSeq_ = false;
	heldMask_ = 0;
	stats_ = FrameSetStats{};
	return Status::ok();
}

FrameSetAssembler::Match FrameSetAssembler::match(const hal::FrameBuffer &f, int64_t edgeNs) const
{
	if (!options_.matchByTime)
		return Match::Take;
	int64_t d = f.exposureMidNs - edgeNs;
	if (d < -options_.matchEarlyNs)
		return Match::Stale;
	if (d > options_.matchLateNs)
		return Match::Early;
	return Match::Take;
}

void FrameSetAssembler::gather(uint32_t i, FrameSet &out, int64_t deadline)
{
	hal::Camera &cam = *cameras_[i];
	// A held frame first: it was too new for the previous set.
	if (heldMask_ & (1u << i)) {
		hal::FrameBuffer f = held_[i];
		switch (match(f, out.triggerNs)) {
		case Match::Take:
			heldMask_ &= ~(1u << i);
			out.frames[i] = f;
			out.presentMask |= 1u << i;
			return;
		case Match::Early:
			return; // still in the future: this camera misses this set
		case Match::Stale:
			heldMask_ &= ~(1u << i);
			++stats_.staleFrames;
			++stats_.stale[i];
			if (!cam.release(f))
				++stats_.errors[i];
			break;
		}
	}
	// Bounded: every stale frame consumes a driver buffer, so a handful of
	// tries drains any backlog.
	for (int attempt = 0; attempt < 16; ++attempt) {
		int64_t remaining = deadline - clock_->nowNs();
		if (remaining < 0)
			remaining = 0;
		hal::FrameBuffer f;
		Status s = cam.dequeue(f, remaining);
		if (!s) {
			if (s.code() != -EAGAIN) {
				++stats_.errors[i];
				PLOG(Camera, Debug, "frameset: camera %u: %s", i, s.message());
			}
			return;
		}
		switch (match(f, out.triggerNs)) {
		case Match::Take:
			f.triggerSeq = out.triggerSeq;
			out.frames[i] = f;
			out.presentMask |= 1u << i;
			return;
		case Match::Stale:
			++stats_.staleFrames;
			++stats_.stale[i];
			if (!cam.release(f))
				++stats_.errors[i];
			continue;
		case Match::Early:
			++stats_.heldFrames;
			held_[i] = f;
			heldMask_ |= 1u << i;
			return;
		}
	}
}

Status FrameSetAssembler::next(FrameSet &out)
{
	if (!trigger_)
		return Status::error(-EBUSY, "frameset: next() before init()");
	if (outstanding_ >= options_.maxOutstanding)
		return Status::error(-ENOBUFS, "frameset: maxOutstanding sets not released");
	hal::TriggerEdge edge;
	Status s = trigger_->waitEdge(edge, options_.edgeTimeoutNs);
	if (!s) {
		if (s.code() == -EAGAIN)
			++stats_.edgeTimeouts;
		return s;
	}
	if (haveSeq_ && edge.seq > lastSeq_ + 1)
		stats_.triggerGaps += edge.seq - lastSeq_ - 1;
	haveSeq_ = true;
	lastSeq_ = edge.seq;

	out.triggerSeq = edge.seq;
	out.triggerNs = edge.timestampNs;
	out.cameraCount = n_;
	out.presentMask = 0;
	// The deadline counts from the edge, so a late wake-up does not extend
	// the frame loop's budget; at worst every camera gets one zero-timeout try.
	int64_t deadline = edge.timestampNs + options_.setTimeoutNs;
	for (uint32_t i = 0; i < n_; ++i) {
		gather(i, out, deadline);
		if (out.has(i))
			out.frames[i].triggerSeq = edge.seq;
	}
	uint32_t all = n_ == 32 ? ~0u : (1u << n_) - 1;
	out.partial = out.presentMask != all;
	out.completeNs = clock_->nowNs();
	for (uint32_t i = 0; i < n_; ++i)
		if (!out.has(i))
			++stats_.missing[i];
	++stats_.sets;
	if (out.partial)
		++stats_.partialSets;
	++outstanding_;
	return Status::ok();
}

Status FrameSetAssembler::release(FrameSet &set)
{
	if (outstanding_ == 0)
		return Status::error(-EINVAL, "frameset: release() without an outstanding set");
	Status first;
	for (uint32_t i = 0; i < n_; ++i) {
		if (!set.has(i))
			continue;
		Status s = cameras_[i]->release(set.frames[i]);
		if (!s && first)
			first = s;
	}
	set.presentMask = 0;
	--outstanding_;
	return first;
}

} // namespace pirouette::frameset
