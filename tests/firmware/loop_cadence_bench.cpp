// SPDX-License-Identifier: Apache-2.0
// The numbers of docs/firmware.md "Cadence and overruns": LoopRunner with
// the real GpioTrigger (output mode, on a fake line) and two fake cameras, a
// processor taking 20, 33 and 40 ms per set; then a 5 s trigger outage (the
// line unplugged) and the CPU time it costs. Real time: about 35 s.
//   build/host-release/tests/firmware/firmware_loop_cadence_bench
// PIROUETTE_CADENCE_SECONDS sets the length of each run (default 10);
// PIROUETTE_CADENCE_RT=1 runs the threads at SCHED_FIFO (realtime.h).
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/gpiod/trigger.h"

#include "fake_rig.h"
#include "loop.h"

using namespace pirouette;
using namespace pirouette::firmware;

namespace {

class NullSink : public hal::PoseSink
{
public:
	const char *name() const override { return "null"; }
	Status publish(const hal::PoseMessage &) override { return Status::ok(); }
};

double percentileMs(std::vector<int64_t> v, double q)
{
	if (v.empty())
		return 0;
	std::sort(v.begin(), v.end());
	return double(v[std::min(v.size() - 1, size_t(double(v.size()) * q))]) * 1e-6;
}

int64_t cpuNs()
{
	rusage u{};
	getrusage(RUSAGE_SELF, &u);
	return (int64_t(u.ru_utime.tv_sec) + u.ru_stime.tv_sec) * 1'000'000'000 +
	       (int64_t(u.ru_utime.tv_usec) + u.ru_stime.tv_usec) * 1000;
}

struct Rig {
	test::PulseBoard board;
	test::PulseLine line{ board };
	hal::MonotonicClock clock;
	gpiod::GpioTrigger trig{ line, clock, gpiod::GpioTriggerOptions{} };
	test::PulsedCamera c0{ board, 0, 0 }, c1{ board, 1, 2'000'000 };
	hal::Camera *cams[2] = { &c0, &c1 };
	test::TimedProcessor proc;
	NullSink sink;
	hal::PoseSink *sinks[1] = { &sink };
	LoopRunner runner;
	FrameLoop loop;
	RealtimeSettings rt;
	RealtimeReport rtReport;
	void start(int64_t costNs)
	{
		hal::TriggerConfig tc;
		tc.pulseWidthUs = 500;
		ASSERT_TRUE(trig.configure(tc));
		proc.costNs = costNs;
		ASSERT_TRUE(loop.init(runner.edgeSource(), cams, 2, clock, clock, proc, sinks, 1, LoopConfig{}));
		ASSERT_TRUE(trig.start());
		// PIROUETTE_CADENCE_RT=1: the runner's threads at SCHED_FIFO 80/70/60
		// (root or CAP_SYS_NICE; refused steps are printed).
		const char *e = getenv("PIROUETTE_CADENCE_RT");
		rt.enabled = e && *e == '1';
		rt.lockMemory = false;
		ASSERT_TRUE(runner.start(loop, trig, &rt, &rtReport));
	}
	void printRealtime() const
	{
		for (const RealtimeStep &s : rtReport.steps())
			if (s.what.find("SCHED_FIFO") != std::string::npos)
				printf("         realtime %s: %s\n", s.what.c_str(), s.ok ? "set" : s.detail.c_str());
	}
};

double seconds()
{
	const char *s = getenv("PIROUETTE_CADENCE_SECONDS");
	return s ? atof(s) : 10.0;
}

} // namespace

TEST(LoopCadence, ProcessingTimesAtThirtyHertz)
{
	const double secs = seconds();
	printf("%-8s %9s %6s %9s %7s %7s %8s %12s %12s\n", "process", "trigger", "sets", "processed", "dropped",
	       "skipped", "overruns", "edge->pub p50", "p99 ms");
	for (int ms : { 20, 33, 40 }) {
		Rig r;
		r.start(int64_t(ms) * 1'000'000);
		common::sleepUntilMonotonicNs(common::monotonicNs() + int64_t(secs * 1e9));
		r.runner.stop();
		r.printRealtime();
		const LoopCounters &c = r.loop.counters();
		const RunnerCounters &rc = r.runner.counters();
		const auto &lat = r.loop.samples(Series::TriggerToPublish);
		printf("%5d ms %6.2f Hz %6llu %9llu %7llu %7llu %8llu %12.1f %12.1f\n", ms, rc.triggerRateHz(),
		       (unsigned long long)c.sets, (unsigned long long)c.frames, (unsigned long long)c.droppedSets,
		       (unsigned long long)r.trig.skippedSlots(), (unsigned long long)rc.edgeOverruns,
		       percentileMs(lat, 0.5), percentileMs(lat, 0.99));
		// The goals are printed, not asserted (a loaded machine can make a
		// thread late); the accounting is exact and asserted.
		const bool goal = std::abs(rc.triggerRateHz() - 30.0) < 0.05 && r.trig.skippedSlots() == 0 &&
				  (ms <= 33 ? c.droppedSets == 0 : c.droppedSets > 0);
		printf("         goal (30.0 Hz, 0 skipped, drops only above 33 ms): %s\n", goal ? "met" : "NOT met");
		EXPECT_EQ(c.sets, c.frames + c.droppedSets + rc.leftAtStop) << ms << " ms";
	}
}

TEST(LoopCadence, FiveSecondTriggerOutageCostsLittleCpu)
{
	Rig r;
	r.start(20'000'000);
	common::sleepUntilMonotonicNs(common::monotonicNs() + 1'000'000'000);
	r.line.gone = true;
	const int64_t cpu0 = cpuNs(), t0 = common::monotonicNs();
	common::sleepUntilMonotonicNs(t0 + 5'000'000'000);
	const int64_t cpu = cpuNs() - cpu0, wall = common::monotonicNs() - t0;
	const bool lost = r.loop.triggerLost();
	r.line.gone = false;
	common::sleepUntilMonotonicNs(common::monotonicNs() + 2'000'000'000);
	const bool back = !r.loop.triggerLost();
	r.runner.stop();
	const double pct = 100.0 * double(cpu) / double(wall);
	printf("5 s outage: CPU %.3f s of %.3f s wall = %.2f %% of one core; lost during it: %s; "
	       "back after it: %s; outages %llu, longest %.1f s\n",
	       double(cpu) * 1e-9, double(wall) * 1e-9, pct, lost ? "yes" : "no", back ? "yes" : "no",
	       (unsigned long long)r.loop.counters().triggerOutages, double(r.loop.counters().longestOutageNs) * 1e-9);
	printf("goal (< 1 %% of a core): %s\n", pct < 1.0 ? "met" : "NOT met");
	EXPECT_LT(pct, 20.0) << "the loop spins through the outage";
	EXPECT_TRUE(lost);
	EXPECT_TRUE(back);
	EXPECT_EQ(r.loop.counters().triggerOutages, 1u);
}
