// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/model_fit_monitor.h"

#include <algorithm>
#include <cmath>

namespace pirouette::core {

bool ModelFitMonitor::configure(const ModelFitMonitorConfig &config)
{
	config_ = config;
	const bool ok = config.window >= 0 && config.window <= kMaxWindow && config.warmup >= 0 &&
			config.offLogDivergence <= config.onLogDivergence && std::isfinite(config.lostLogDivergence) &&
			config.flaggedConfidence >= 0.f && config.flaggedConfidence <= 1.f;
	if (!ok)
		config_.window = 0;
	restart();
	return ok;
}

void ModelFitMonitor::restart()
{
	flagged_ = started_ = false;
	count_ = head_ = 0;
	skip_ = config_.warmup;
	sum_ = 0.0;
}

bool ModelFitMonitor::add(float divergence)
{
	if (config_.window <= 0)
		return false;
	started_ = true;
	if (skip_ > 0) {
		skip_--;
		return flagged_;
	}
	// A non-finite divergence counts as far off; 0 as a perfect fit.
	return push(!std::isfinite(divergence) ? 10.f : std::log(std::max(divergence, 1e-6f)));
}

bool ModelFitMonitor::addLost()
{
	if (config_.window <= 0 || !started_ || skip_ > 0)
		return flagged_;
	return push(config_.lostLogDivergence);
}

bool ModelFitMonitor::push(float v)
{
	const int w = config_.window;
	if (count_ == w) {
		sum_ -= values_[size_t(head_)];
		count_--;
	}
	values_[size_t(head_)] = v;
	sum_ += v;
	count_++;
	head_ = (head_ + 1) % w;
	if (count_ < w)
		return flagged_;
	const double m = meanLogDivergence();
	if (!flagged_ && m > double(config_.onLogDivergence))
		flagged_ = true;
	else if (flagged_ && m < double(config_.offLogDivergence))
		flagged_ = false;
	return flagged_;
}

} // namespace pirouette::core
