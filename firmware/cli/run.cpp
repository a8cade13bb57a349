// SPDX-License-Identifier: Apache-2.0
// `pirouette run --sim --rig RIG --model M`: the firmware as it runs on the
// box, on the simulated rig (sim composition root): threaded frame loop,
// evidence, tracker, pose sink; prints the per-stage perf counters at the end.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>

#include "cli/command.h"
#include "loop.h"
#include "loop_pipeline.h"
#include "roots/sim_root.h"
#include "roots/trackers.h"

using namespace pirouette;

namespace pirouette::cli {

namespace {

class MonotonicPerfClock : public hal::Clock
{
public:
	int64_t nowNs() const override
	{
		timespec ts{};
		clock_gettime(CLOCK_MONOTONIC, &ts);
		return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
	}
	void sleepUntilNs(int64_t) override {}
};

// Prints one line per second of rig time (never blocks: stdout is the host's).
class PrintSink : public hal::PoseSink
{
public:
	uint64_t published = 0, tracking = 0;
	const char *name() const override { return "stdout"; }
	Status publish(const hal::PoseMessage &p) override
	{
		published++;
		tracking += (p.status & hal::kPoseTracking) != 0;
		if (p.frameSeq % 30 == 0)
			printf("frame %6llu  status 0x%02x  confidence %.3f  root %.0f %.0f %.0f mm\n",
			       (unsigned long long)p.frameSeq, p.status, p.confidence, p.rootPositionMm[0], p.rootPositionMm[1],
			       p.rootPositionMm[2]);
		return Status::ok();
	}
};

int runRun(int argc, char **argv)
{
	std::string rigPath = "config/rigs/sim4.yaml", modelPath, simConfig;
	int frames = 300;
	bool sim = false;
	firmware::TrackerOptions topt;
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		if (a == "--sim")
			sim = true;
		else if (a == "--rig" && i + 1 < argc)
			rigPath = argv[++i];
		else if (a == "--model" && i + 1 < argc)
			modelPath = argv[++i];
		else if (a == "--faults" && i + 1 < argc)
			simConfig = argv[++i];
		else if (a == "--frames" && i + 1 < argc)
			frames = atoi(argv[++i]);
		else if (a == "--particles" && i + 1 < argc)
			topt.particles = atoi(argv[++i]);
		else if (a == "--tracker" && i + 1 < argc) {
			if (!firmware::parseTrackerKind(argv[++i], topt.kind)) {
				fprintf(stderr, "pirouette run: unknown tracker %s\n", argv[i]);
				return 2;
			}
		} else {
			printf("usage: pirouette run --sim --model M [--rig RIG] [--faults FILE] [--frames N]\n"
			       "                     [--particles N] [--tracker ours|fomm|pose-vlmm|apf]\n"
			       "Runs the firmware (threaded frame loop) on the simulated rig with the sim's\n"
			       "synthetic walker as the subject; hardware roots come with the hardware backends.\n");
			return a == "--help" || a == "-h" ? 0 : 2;
		}
	}
	if (!sim || modelPath.empty()) {
		fprintf(stderr, "pirouette run: only the simulated rig is wired up (--sim), and --model is required\n");
		return 2;
	}
	firmware::SimRoot root;
	std::string error;
	if (!root.build(rigPath, simConfig, 1, &error)) {
		fprintf(stderr, "pirouette run: %s\n", error.c_str());
		return 1;
	}
	firmware::TrackerBundle bundle;
	if (!bundle.build(modelPath, float(root.rig.frameRateHz), topt, &error)) {
		fprintf(stderr, "pirouette run: %s\n", error.c_str());
		return 1;
	}
	MonotonicPerfClock perf;
	firmware::TrackingPipeline pipeline;
	if (Status s = pipeline.init(root.rig, bundle.body, bundle.blobShapes(), *bundle.tracker, perf); !s) {
		fprintf(stderr, "pirouette run: pipeline: %s\n", s.message());
		return 1;
	}
	PrintSink sink;
	hal::PoseSink *sinks[1] = { &sink };
	firmware::FrameLoop loop;
	if (Status s = loop.init(root.world.trigger(), root.cameras.data(), root.cameraCount, root.world.clock(), perf,
				 pipeline, sinks, 1);
	    !s) {
		fprintf(stderr, "pirouette run: frame loop: %s\n", s.message());
		return 1;
	}
	firmware::LoopRunner runner;
	runner.start(loop);
	while (runner.running() && sink.published < uint64_t(frames))
		std::this_thread::sleep_for(std::chrono::milliseconds(20));
	runner.stop();

	const firmware::LoopCounters &c = loop.counters();
	printf("\n%llu frames, %llu tracking, deadline misses %llu, partial sets %llu\n", (unsigned long long)c.frames,
	       (unsigned long long)sink.tracking, (unsigned long long)c.deadlineMisses, (unsigned long long)c.partialSets);
	printf("%-10s %10s %10s %10s %12s\n", "stage", "mean ms", "max ms", "budget ms", "over budget");
	for (const auto &b : firmware::kStageBudgets) {
		const firmware::PerfCounter &pc = c.stage[size_t(b.stage)];
		printf("%-10s %10.3f %10.3f %10.3f %12llu\n", b.name, pc.meanNs() * 1e-6, double(pc.maxNs) * 1e-6,
		       double(b.budgetNs) * 1e-6, (unsigned long long)pc.overBudget);
	}
	const firmware::PipelineCounters &p = pipeline.counters();
	printf("learning %llu, tracked %llu, lost %llu, re-initialisations %llu, re-acquisitions %llu\n",
	       (unsigned long long)p.learningFrames, (unsigned long long)p.trackedFrames, (unsigned long long)p.lostFrames,
	       (unsigned long long)p.reinitialisations, (unsigned long long)p.reacquisitions);
	return 0;
}

} // namespace

static const Registrar kReg{ { "run", "run the firmware frame loop (simulated rig: --sim)", runRun } };

} // namespace pirouette::cli
