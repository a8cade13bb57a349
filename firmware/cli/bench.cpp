// SPDX-License-Identifier: Apache-2.0
// `pirouette bench speed --model M`: per-frame tracker-core time (predict +
//   blob-KL update + resample) against the particle count, on one core.
// `pirouette bench accuracy RECORDING --model M`: ours vs the baselines of
//   paper §7 over several seeded runs of `pirouette track`'s pipeline; prints a
//   markdown table (mean / median 3-D error over 15 joints, share > 150 mm).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "pirouette/core/blob_scorer.h"

#include "cli/args.h"
#include "cli/bench_evidence.h"
#include "cli/bench_suite.h"
#include "cli/command.h"
#include "cli/error_budget.h"
#include "loop_replay.h"

using namespace pirouette;

namespace pirouette::cli {

namespace {

double threadCpuSeconds()
{
	timespec ts{};
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

int benchSpeed(int argc, char **argv)
{
	std::string modelPath;
	std::vector<int> counts = { 100, 200, 500, 1000, 2000 };
	int frames = 300;
	firmware::TrackerOptions topt;
	const char *usageText =
		"usage: pirouette bench speed --model M [--particles 100,200,500,1000,2000] [--frames N] [--tracker T]\n"
		"                           [--param NAME=V ...]\n";
	if (wantsHelp(argc, argv, 1)) {
		fputs(usageText, stdout);
		return 0;
	}
	ArgReader args("pirouette bench speed", argc, argv);
	while (args.next()) {
		if (args.is("--model"))
			args.value(modelPath);
		else if (args.is("--particles"))
			args.intList(counts, 1, 1 << 20);
		else if (args.is("--frames"))
			args.intValue(frames, 1, 1'000'000);
		else if (args.is("--tracker")) {
			std::string k;
			if (args.value(k) && !firmware::parseTrackerKind(k.c_str(), topt.kind))
				args.fail(std::string("--tracker: expected ") + firmware::kTrackerKindNames +
					  ", got '" + k + "'");
		} else if (args.is("--param")) {
			std::string v, err;
			if (args.value(v) && !firmware::parseTrackerParam(v.c_str(), topt, &err))
				args.fail(err);
		} else
			args.unknown();
	}
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette bench speed --help`)\n", args.error().c_str());
		return 2;
	}
	if (modelPath.empty()) {
		fprintf(stderr, "pirouette bench speed: --model is required\n");
		return 2;
	}
	printf("| tracker | particles | core us/frame (CPU) | ns/particle |\n|---|---:|---:|---:|\n");
	for (int n : counts) {
		fprintf(stderr, "  bench speed: %d particles, %d frames\n", n, frames); // progress
		topt.particles = n;
		firmware::TrackerBundle b;
		std::string error;
		if (!b.build(modelPath, 30.f, topt, &error)) {
			fprintf(stderr, "pirouette bench speed: %s\n", error.c_str());
			return 1;
		}
		evidence::AppearanceModel appearance;
		if (!appearance.init(b.blobShapes(), body::kNumSegments)) {
			fprintf(stderr, "pirouette bench speed: bad blob shapes in the model\n");
			return 1;
		}
		core::BlobKlScorer scorer;
		(void)scorer.init(b.body, appearance, b.scorer);
		// Evidence: the appearance of the tracker's first predicted pose, a
		// stand-in of the same size as a real blob fit.
		(void)b.tracker->predict();
		core::Pose pred[1];
		if (b.tracker->predictedPoses(pred, 1) < 1)
			pred[0] = b.tracker->estimate().pose;
		body::Pose<float> p;
		core::poseFromEstimate(pred[0], p);
		std::array<body::BoneFrame<float>, body::kNumSegments> bones;
		body::boneFrames(b.body, p, bones);
		std::array<evidence::BoneFrame, body::kNumSegments> eb;
		for (int i = 0; i < body::kNumSegments; ++i) {
			eb[size_t(i)].rotation = bones[size_t(i)].rotation;
			eb[size_t(i)].origin = bones[size_t(i)].origin;
		}
		evidence::BlobMixture g;
		appearance.generate(eb, g);
		scorer.setEvidence(g);
		for (int w = 0; w < 20; ++w) {
			(void)b.tracker->predict();
			(void)b.tracker->update(scorer);
		}
		const double t0 = threadCpuSeconds();
		for (int f = 0; f < frames; ++f) {
			(void)b.tracker->predict();
			(void)b.tracker->update(scorer);
		}
		const double us = (threadCpuSeconds() - t0) * 1e6 / frames;
		printf("| %s | %d | %.0f | %.0f |\n", b.tracker->name(), n, us, us * 1000.0 / n);
		fflush(stdout);
	}
	return 0;
}

int benchAccuracy(int argc, char **argv)
{
	TrackRunOptions base;
	int runs = 5;
	std::vector<std::string> trackers = { "ours", "fomm", "pose-vlmm", "apf", "latent-apf" };
	std::vector<int> counts = { 200 };
	if (wantsHelp(argc, argv, 1)) {
		printf("usage: pirouette bench accuracy RECORDING --model M [--runs R] [--particles 200,500]\n"
		       "                 [--trackers ours,fomm,pose-vlmm,apf,latent-apf] [--frames N] [--force-loss F]\n"
		       "                 [--init-from-groundtruth] [--param NAME=V]\n");
		return 0;
	}
	ArgReader args("pirouette bench accuracy", argc, argv);
	while (args.next()) {
		if (args.is("--model"))
			args.value(base.modelPath);
		else if (args.is("--runs"))
			args.intValue(runs, 1, 100'000);
		else if (args.is("--particles"))
			args.intList(counts, 1, 1 << 20);
		else if (args.is("--frames"))
			args.intValue(base.maxFrames, 1, 100'000'000);
		else if (args.is("--param")) {
			std::string v, err;
			if (args.value(v) && !firmware::parseTrackerParam(v.c_str(), base.tracker, &err))
				args.fail(err);
		} else if (args.is("--init-from-groundtruth"))
			base.initFromGroundTruth = true;
		else if (args.is("--force-loss")) {
			uint64_t f = 0;
			if (args.u64Value(f))
				base.forceLossFrames.push_back(f);
		} else if (args.is("--trackers")) {
			if (args.stringList(trackers))
				for (const std::string &t : trackers)
					if (firmware::TrackerKind k; !firmware::parseTrackerKind(t.c_str(), k))
						args.fail(std::string("--trackers: expected ") +
							  firmware::kTrackerKindNames + ", got '" + t + "'");
		} else if (!args.positional(base.recordingDir))
			args.unknown();
	}
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette bench accuracy --help`)\n", args.error().c_str());
		return 2;
	}
	if (base.recordingDir.empty() || base.modelPath.empty()) {
		fprintf(stderr, "pirouette bench accuracy: RECORDING and --model are required\n");
		return 2;
	}
	printf("| tracker | particles | runs | mean error mm (mean ± sd over runs) | median mm | > 150 mm | lost frames | re-acq. frames | fps |\n");
	printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
	for (const std::string &t : trackers) {
		for (int n : counts) {
			std::vector<double> means, medians, shares, fps, lost, reacq;
			for (int r = 0; r < runs; ++r) {
				TrackRunOptions o = base;
				if (!firmware::parseTrackerKind(t.c_str(), o.tracker.kind)) {
					fprintf(stderr, "pirouette bench accuracy: unknown tracker %s\n", t.c_str());
					return 2;
				}
				o.tracker.particles = n;
				o.tracker.seed = uint64_t(r + 1);
				TrackRunResult res;
				std::string error;
				if (!runTrackOnRecording(o, res, &error)) {
					fprintf(stderr, "pirouette bench accuracy: %s\n", error.c_str());
					return 1;
				}
				means.push_back(res.trackedGtFrames ? res.meanErrorMm : NAN);
				if (!res.trackedGtFrames)
					res.medianErrorMm = NAN;
				medians.push_back(res.medianErrorMm);
				shares.push_back(res.shareOver150);
				fps.push_back(res.wallSeconds > 0 ? double(res.loop.frames) / res.wallSeconds : 0.0);
				lost.push_back(double(res.lostFrames));
				for (int f : res.reacquisitionFrames)
					reacq.push_back(f);
				fprintf(stderr, "  %s %d particles run %d: %s\n", t.c_str(), n, r + 1,
					summaryLine(o, res).c_str());
			}
			auto mean = [](const std::vector<double> &v) {
				double s = 0;
				int k = 0;
				for (double x : v)
					if (std::isfinite(x)) {
						s += x;
						k++;
					}
				return k ? s / k : NAN;
			};
			auto sd = [&](const std::vector<double> &v) {
				const double m = mean(v);
				double s = 0;
				int k = 0;
				for (double x : v)
					if (std::isfinite(x)) {
						s += (x - m) * (x - m);
						k++;
					}
				return k > 1 ? std::sqrt(s / (k - 1)) : 0.0;
			};
			// Mean over the forced losses that were re-acquired (error < 150
			// mm again); the ones never re-acquired are counted apart.
			char re[48] = "-";
			std::vector<double> got;
			for (double f : reacq)
				if (f >= 0)
					got.push_back(f);
			const size_t never = reacq.size() - got.size();
			if (!got.empty() && never)
				snprintf(re, sizeof(re), "%.1f (%zu of %zu never)", mean(got), never, reacq.size());
			else if (!got.empty())
				snprintf(re, sizeof(re), "%.1f", mean(got));
			else if (never)
				snprintf(re, sizeof(re), "never (%zu)", never);
			printf("| %s | %d | %d | %.1f ± %.1f | %.1f | %.1f%% | %.0f | %s | %.1f |\n", t.c_str(), n,
			       runs, mean(means), sd(means), mean(medians), 100.0 * mean(shares), mean(lost), re,
			       mean(fps));
			fflush(stdout);
		}
	}
	return 0;
}

// `pirouette bench floor RECORDING --model M`: the model floor taken apart
// (cli/error_budget.h, modelFloorBreakdown): latent or true joint angles on
// the tracker's or the rendered subject's body, per joint.
int benchFloor(int argc, char **argv)
{
	std::string recording, modelPath;
	ArgReader args("pirouette bench floor", argc, argv);
	while (args.next()) {
		if (args.is("--help") || args.is("-h")) {
			printf("usage: pirouette bench floor RECORDING --model M\n");
			return 0;
		} else if (args.is("--model"))
			args.value(modelPath);
		else if (!args.positional(recording))
			args.unknown();
	}
	if (!args.failed() && (recording.empty() || modelPath.empty()))
		args.fail("RECORDING and --model are required");
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette bench floor --help`)\n", args.error().c_str());
		return 2;
	}
	firmware::TrackerBundle bundle;
	std::string err;
	ModelFloorBreakdown b;
	if (!bundle.build(modelPath, 30.f, firmware::TrackerOptions{}, &err) ||
	    !modelFloorBreakdown(recording, bundle, nullptr, b, &err)) {
		fprintf(stderr, "pirouette bench floor: %s\n", err.c_str());
		return 1;
	}
	printf("%d frames; latent optimum: theta rms %.1f deg from the truth\n", b.frames,
	       b.thetaRmsRad * 180.0 / M_PI);
	printf("root free: mean shift (%.0f, %.0f, %.0f) mm, mean rotation %.1f deg, mean rotation vector in the "
	       "pelvis frame (%.1f, %.1f, %.1f) deg\n",
	       b.rootShiftMm.x(), b.rootShiftMm.y(), b.rootShiftMm.z(), b.rootAngleRad * 180.0 / M_PI,
	       b.rootTiltRad.x() * 180.0 / M_PI, b.rootTiltRad.y() * 180.0 / M_PI, b.rootTiltRad.z() * 180.0 / M_PI);
	printf("| joint angles | body | mean mm |");
	for (const char *j : body::kEvalJointNames)
		printf(" %s |", j);
	printf("\n|---|---|---:|");
	for (int j = 0; j < body::kNumEvalJoints; ++j)
		printf("---:|");
	printf("\n");
	const struct {
		const char *theta, *body;
		const FloorRow *row;
	} rows[] = { { "latent x*", "tracker", &b.latentTracker },
		     { "latent x*", "rendered subject", &b.latentTruth },
		     { "latent, nearest in joints", "tracker", &b.jointTracker },
		     { "latent, nearest in joints", "rendered subject", &b.jointTruth },
		     { "latent, nearest in joints, root free", "tracker (model floor)", &b.freeTracker },
		     { "latent, nearest in joints, root free", "rendered subject", &b.freeTruth },
		     { "true", "tracker", &b.trueTracker },
		     { "true", "rendered subject", &b.trueTruth } };
	for (const auto &r : rows) {
		printf("| %s | %s | %.1f |", r.theta, r.body, r.row->meanMm);
		for (double v : r.row->jointMm)
			printf(" %.0f |", v);
		printf("\n");
	}
	return 0;
}

int runBench(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) { // `bench SUB --help`: the SUB's
		printf("usage: pirouette bench speed --model M [--particles 100,200,500,1000,2000] [--frames N] [--tracker T]\n"
		       "       pirouette bench accuracy RECORDING --model M [--runs R] [--particles 200,500]\n"
		       "                 [--trackers ours,fomm,pose-vlmm,apf,latent-apf] [--frames N] [--force-loss F] [--init-from-groundtruth] [--param NAME=V]\n"
		       "       pirouette bench evidence RECORDING [--yaw 0,45,90,180]\n"
		       "       pirouette bench floor RECORDING --model M   (the model floor taken apart)\n"
		       "       pirouette bench suite CONFIG.yaml --out DIR [--seeds N] [--rigs sim4,sim5] [--trackers ...]\n"
		       "                 [--particles 500] [--segment-frames 90] [--quick] (--help for all)\n");
		return argc < 2 ? 2 : 0;
	}
	if (!strcmp(argv[1], "speed"))
		return benchSpeed(argc - 1, argv + 1);
	if (!strcmp(argv[1], "accuracy"))
		return benchAccuracy(argc - 1, argv + 1);
	if (!strcmp(argv[1], "evidence"))
		return benchEvidence(argc - 1, argv + 1);
	if (!strcmp(argv[1], "floor"))
		return benchFloor(argc - 1, argv + 1);
#ifdef PIROUETTE_HAVE_BENCH_SUITE
	if (!strcmp(argv[1], "suite"))
		return benchSuite(argc - 1, argv + 1);
#endif
	fprintf(stderr, "pirouette bench: unknown mode '%s' (speed, accuracy, evidence, floor, suite)\n", argv[1]);
	return 2;
}

} // namespace

const Subcommand kBenchSubs[] = { { "speed" }, { "accuracy" }, { "evidence" }, { "floor" },
#ifdef PIROUETTE_HAVE_BENCH_SUITE
				  { "suite" },
#endif
				  { nullptr } };

static const Registrar kReg{
	{ "bench",
	  "tracker benchmarks: speed (core time vs particles), accuracy (ours vs baselines), evidence (fit from the truth), floor (the model floor taken apart)",
	  runBench, kBenchSubs }
};

} // namespace pirouette::cli
