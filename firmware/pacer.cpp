// SPDX-License-Identifier: Apache-2.0
#include "pacer.h"

#include <cerrno>

namespace pirouette::firmware {

Status Pacer::init(hal::Clock &realClock, int64_t maxLagNs)
{
	if (maxLagNs <= 0)
		return Status::error(-EINVAL, "pacer: maxLagNs must be > 0");
	clock_ = &realClock;
	maxLagNs_ = maxLagNs;
	anchored_ = false;
	stats_ = {};
	return Status::ok();
}

void Pacer::pace(int64_t streamNs)
{
	if (!clock_)
		return;
	paceOnce(streamNs);
	stats_.lastOutNs = clock_->nowNs();
	if (stats_.frames == 1)
		stats_.firstOutNs = stats_.lastOutNs;
}

void Pacer::paceOnce(int64_t streamNs)
{
	stats_.frames++;
	const int64_t now = clock_->nowNs();
	const bool backwards = anchored_ && streamNs < lastStream_;
	lastStream_ = streamNs;
	if (!anchored_ || backwards) {
		if (anchored_)
			stats_.reanchors++;
		anchored_ = true;
		anchorReal_ = now;
		anchorStream_ = streamNs;
		return;
	}
	const int64_t target = anchorReal_ + (streamNs - anchorStream_);
	if (now > target + maxLagNs_) {
		stats_.reanchors++;
		anchorReal_ = now;
		anchorStream_ = streamNs;
		return;
	}
	if (now < target) {
		stats_.waited++;
		clock_->sleepUntilNs(target);
		return;
	}
	stats_.late++;
	if (now - target > stats_.maxLateNs)
		stats_.maxLateNs = now - target;
}

} // namespace pirouette::firmware
