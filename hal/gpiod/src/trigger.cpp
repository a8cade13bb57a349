// SPDX-License-Identifier: Apache-2.0
#include "pirouette/gpiod/trigger.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "pirouette/common/log.h"

namespace pirouette::gpiod {

using Mode = hal::TriggerConfig::Mode;

GpioTrigger::GpioTrigger(GpioLine &line, hal::Clock &clock, const GpioTriggerOptions &options)
	: line_(line), clock_(clock), options_(options)
{
	options_.chip[sizeof(options_.chip) - 1] = '\0';
}

GpioTrigger::~GpioTrigger()
{
	if (state_ != State::Closed)
		line_.release();
}

int64_t GpioTrigger::slotNs(uint64_t k) const
{
	// t0 + k * 1e9 * den / num without overflow or drift.
	const uint64_t num = config_.rateNum, den = config_.rateDen;
	const uint64_t unit = 1000000000ull * den;
	return t0_ + static_cast<int64_t>((k / num) * unit + ((k % num) * unit) / num);
}

Status GpioTrigger::request()
{
	int r;
	if (config_.mode == Mode::Output)
		r = line_.requestOutput(options_.chip, options_.line, !config_.activeHigh, 0);
	else
		r = line_.requestEdges(options_.chip, options_.line, !config_.activeHigh);
	if (r < 0) {
		PLOG(Trigger, Error, "gpio: cannot request %s line %u: %s", options_.chip, options_.line,
		     std::strerror(-r));
		return Status::error(r, "gpio: cannot request the trigger line");
	}
	return Status::ok();
}

Status GpioTrigger::configure(const hal::TriggerConfig &config)
{
	if (state_ == State::Streaming || state_ == State::Recovering)
		return Status::error(-EBUSY, "gpio: configure() while running; stop() first");
	// num * den bounded so the exact schedule arithmetic cannot overflow.
	if (config.rateNum == 0 || config.rateDen == 0 ||
	    static_cast<uint64_t>(config.rateNum) * config.rateDen > 1'000'000'000ull)
		return Status::error(-EINVAL, "gpio: rate must be a positive fraction, num * den <= 1e9");
	int64_t period = static_cast<int64_t>(1000000000ull * config.rateDen / config.rateNum);
	if (config.mode == Mode::Output &&
	    (config.pulseWidthUs == 0 || static_cast<int64_t>(config.pulseWidthUs) * 1000 >= period))
		return Status::error(-EINVAL, "gpio: pulse width must be > 0 and shorter than the period");
	if (state_ == State::Configured)
		line_.release();
	state_ = State::Closed;
	config_ = config;
	periodNs_ = period;
	requestFailed_ = false;
	Status s = request();
	if (!s) {
		requestFailed_ = true;
		return s;
	}
	state_ = State::Configured;
	return Status::ok();
}

Status GpioTrigger::startWithoutLine()
{
	if (state_ != State::Closed || !requestFailed_)
		return Status::error(-EBUSY, "gpio: startWithoutLine() needs a configure() that failed to request");
	t0_ = clock_.nowNs();
	slot_ = 0;
	seq_ = 0;
	haveEdge_ = false;
	state_ = State::Recovering;
	nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
	return Status::ok();
}

Status GpioTrigger::start()
{
	if (state_ != State::Configured)
		return Status::error(-EBUSY, "gpio: start() needs state Configured");
	t0_ = clock_.nowNs();
	slot_ = 0;
	seq_ = 0;
	haveEdge_ = false;
	state_ = State::Streaming;
	return Status::ok();
}

Status GpioTrigger::stop()
{
	if (state_ == State::Recovering) {
		line_.release();
		state_ = State::Closed;
		return Status::ok();
	}
	if (state_ != State::Streaming)
		return Status::error(-EBUSY, "gpio: stop() needs state Streaming");
	if (config_.mode == Mode::Output)
		line_.setValue(0);
	state_ = State::Configured;
	return Status::ok();
}

Status GpioTrigger::lineFailed(int err, const char *what)
{
	++stats_.lineErrors;
	PLOG(Trigger, Warn, "gpio: %s (%s), re-requesting the line", what, std::strerror(-err));
	line_.release();
	state_ = State::Recovering;
	nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
	return Status::error(err, what);
}

Status GpioTrigger::waitOutput(hal::TriggerEdge &out, int64_t timeoutNs)
{
	int64_t now = clock_.nowNs();
	int64_t slot = slotNs(slot_);
	if (slot_ == 0 && now > slot + options_.maxLateNs) {
		// The first wait after start() (or a re-request) starts the
		// schedule: the time the run took to get here is not skipped slots.
		t0_ = now;
		slot = t0_;
	}
	if (now > slot + options_.maxLateNs) {
		// The loop overran: skip to the next slot still ahead rather than
		// firing a burst of late pulses.
		const uint64_t unit = 1000000000ull * config_.rateDen;
		uint64_t k = static_cast<uint64_t>(now - options_.maxLateNs - t0_) * config_.rateNum / unit;
		if (k < slot_)
			k = slot_;
		while (slotNs(k) + options_.maxLateNs < now)
			++k;
		stats_.skippedSlots += k - slot_;
		slot_ = k;
		slot = slotNs(slot_);
	}
	if (slot > now + timeoutNs) {
		clock_.sleepUntilNs(now + timeoutNs);
		++stats_.timeouts;
		return Status::error(-EAGAIN, "gpio: next pulse is beyond the timeout");
	}
	clock_.sleepUntilNs(slot);
	int r = line_.setValue(1);
	if (r < 0)
		return lineFailed(r, "gpio: cannot drive the trigger line");
	// The pulse's time is when the line went active (read after the write,
	// so it includes the syscall latency).
	int64_t ts = clock_.nowNs();
	clock_.sleepUntilNs(ts + static_cast<int64_t>(config_.pulseWidthUs) * 1000);
	r = line_.setValue(0);
	if (r < 0)
		return lineFailed(r, "gpio: cannot release the trigger line");
	out.seq = seq_++;
	out.timestampNs = ts;
	++slot_;
	++stats_.pulses;
	return Status::ok();
}

Status GpioTrigger::waitExternal(hal::TriggerEdge &out, int64_t timeoutNs)
{
	int r = line_.waitEdge(timeoutNs);
	if (r < 0)
		return lineFailed(r, "gpio: waiting for an edge failed");
	if (r == 0) {
		++stats_.timeouts;
		return Status::error(-EAGAIN, "gpio: no sync edge before the timeout");
	}
	GpioLine::Edge e;
	r = line_.readEdge(e);
	if (r < 0)
		return lineFailed(r, "gpio: reading an edge failed");
	if (haveEdge_) {
		int64_t gap = e.timestampNs - lastEdgeNs_;
		// Edges missed by the kernel queue or a glitchy master: a gap of
		// n periods means n - 1 edges were missed.
		int64_t periods = (gap + periodNs_ / 2) / periodNs_;
		if (periods > 1) {
			stats_.missedEdges += static_cast<uint64_t>(periods - 1);
			seq_ += static_cast<uint64_t>(periods - 1);
		}
	}
	haveEdge_ = true;
	lastEdgeNs_ = e.timestampNs;
	out.seq = seq_++;
	out.timestampNs = e.timestampNs;
	++stats_.edges;
	return Status::ok();
}

Status GpioTrigger::waitEdge(hal::TriggerEdge &out, int64_t timeoutNs)
{
	if (timeoutNs < 0)
		timeoutNs = 0;
	if (state_ == State::Recovering) {
		// Blocks like a timeout would (until the next re-request or the
		// timeout, whichever is first): a lost line never makes the caller spin.
		const int64_t deadline = clock_.nowNs() + timeoutNs;
		if (clock_.nowNs() < nextReopenNs_) {
			clock_.sleepUntilNs(std::min(nextReopenNs_, deadline));
			if (clock_.nowNs() < nextReopenNs_) {
				++stats_.lostWaits;
				return Status::error(-ENODEV, "gpio: trigger line lost, waiting to re-request");
			}
		}
		nextReopenNs_ = clock_.nowNs() + options_.reopenIntervalNs;
		if (!request()) {
			clock_.sleepUntilNs(std::min(nextReopenNs_, std::max(deadline, clock_.nowNs())));
			++stats_.lostWaits;
			return Status::error(-ENODEV, "gpio: trigger line lost, waiting to re-request");
		}
		PLOG(Trigger, Info, "gpio: trigger line is back");
		state_ = State::Streaming;
		// Restart the schedule; seq keeps counting so sets stay ordered.
		t0_ = clock_.nowNs();
		slot_ = 0;
		haveEdge_ = false;
	}
	if (state_ != State::Streaming)
		return Status::error(-EBUSY, "gpio: waitEdge() needs state Streaming");
	return config_.mode == Mode::Output ? waitOutput(out, timeoutNs) : waitExternal(out, timeoutNs);
}

} // namespace pirouette::gpiod
