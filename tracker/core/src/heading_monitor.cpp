// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/heading_monitor.h"

namespace pirouette::core {

bool HeadingMonitor::configure(const HeadingMonitorConfig &config)
{
	phase_ = Phase::Off;
	count_ = head_ = wait_ = 0;
	sumGain_ = sumRatio_ = 0.0;
	if (config.window < 0 || config.window > kMaxWindow || config.period < 1 || config.holdoff < 0 ||
	    config.earlyChecks < 0) {
		config_ = HeadingMonitorConfig{};
		config_.window = 0;
		return false;
	}
	config_ = config;
	return true;
}

void HeadingMonitor::restart()
{
	count_ = head_ = wait_ = 0;
	sumGain_ = sumRatio_ = 0.0;
	phase_ = config_.window > 0 ? Phase::Acquisition : Phase::Off;
}

void HeadingMonitor::turned()
{
	count_ = head_ = 0;
	sumGain_ = sumRatio_ = 0.0;
	const bool steady = config_.window > 0 && config_.steadyMargin >= 0.f;
	phase_ = steady ? Phase::Steady : Phase::Off;
	wait_ = config_.holdoff;
}

bool HeadingMonitor::due()
{
	if (phase_ == Phase::Off)
		return false;
	if (phase_ == Phase::Acquisition)
		return true;
	if (wait_ > 0) {
		wait_--;
		return false;
	}
	wait_ = config_.period - 1;
	return true;
}

bool HeadingMonitor::add(float gain, float logRatio)
{
	if (phase_ == Phase::Off)
		return false;
	const int w = config_.window;
	if (count_ == w) { // steady: slide (the acquisition window never fills past w)
		sumGain_ -= gain_[size_t(head_)];
		sumRatio_ -= ratio_[size_t(head_)];
		count_--;
	}
	gain_[size_t(head_)] = gain;
	ratio_[size_t(head_)] = logRatio;
	sumGain_ += gain;
	sumRatio_ += logRatio;
	count_++;
	head_ = (head_ + 1) % w;
	if (count_ < w) {
		// Early turn of the acquisition phase: a clear gain before the
		// window is full.
		const bool early = phase_ == Phase::Acquisition && config_.earlyChecks > 0 &&
				   count_ >= config_.earlyChecks && meanGain() > double(config_.earlyMargin) &&
				   meanLogRatio() < double(config_.acquireMaxLogRatio);
		return early;
	}
	const float margin = phase_ == Phase::Acquisition ? config_.acquireMargin : config_.steadyMargin;
	const double maxRatio =
		double(phase_ == Phase::Acquisition ? config_.acquireMaxLogRatio : config_.steadyMaxLogRatio);
	const bool turn = meanGain() > double(margin) && meanLogRatio() < maxRatio;
	if (turn)
		return true; // the caller turns and calls turned()
	if (phase_ == Phase::Acquisition) {
		// Kept: the acquisition decision is made; go on testing in the
		// steady phase, from an empty window (the acquisition frames do not
		// count twice).
		count_ = head_ = 0;
		sumGain_ = sumRatio_ = 0.0;
		phase_ = config_.steadyMargin >= 0.f ? Phase::Steady : Phase::Off;
		wait_ = config_.period - 1;
	}
	return false;
}

} // namespace pirouette::core
