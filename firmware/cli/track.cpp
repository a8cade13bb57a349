// SPDX-License-Identifier: Apache-2.0
// `pirouette track RECORDING --model M --out DIR`: offline tracking of a
// recording (docs/recording-format.md) through the real frame loop (replay
// trigger + cameras -> frame-set assembly -> evidence -> tracker), writing
// poses.csv, poses.bvh, errors.csv, errors.png, summary.json and overlay/
// into DIR (cli/track_output.h).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "pirouette/common/log.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/replay.h"

#include "cli/args.h"
#include "cli/command.h"
#include "cli/error_budget.h"
#include "cli/track_output.h"
#include "loop_replay.h"

namespace pirouette::cli {

namespace {

// The rendered subject's body (groundtruth.bvh retargeted), for comparing a
// calibrated body with.
bool truthBody(const std::string &recording, body::BodyModelF &out)
{
	try {
		mocap::LoadOptions lo;
		lo.bvhUnitMm = 1.0;
		out = mocap::retarget(mocap::loadBvh(recording + "/groundtruth.bvh", lo)).model.cast<float>();
		return true;
	} catch (const std::exception &) {
		return false;
	}
}

void usage(FILE *out)
{
	fprintf(out, "usage: pirouette track RECORDING --model M --out DIR [options]\n%s", kTrackerOptionsUsage);
	fprintf(out, "  --frames N        track only the first N frames after the background ones\n"
		     "  --overlay-every K overlay PNGs every K-th frame (default 10; 0 = none)\n"
		     "  --force-loss F    force a loss at frame F (re-acquisition test; repeatable)\n"
		     "  --init-from-groundtruth  start at the ground truth's root and heading instead of the search\n"
		     "  --init-yaw-offset DEG    with --init-from-groundtruth: start turned by DEG about the vertical\n"
		     "                    (180: a reversed start, to measure the front/back check)\n"
		     "  --force           replace an existing non-empty --out (never the recording, the working\n"
		     "                    directory or a directory holding them)\n"
		     "  --calibration NAME=V  visitor calibration setting (rounds=2, frames_per_round=30, ...;\n"
		     "                    repeatable; loop_replay.h parseCalibrationParam)\n"
		     "  --body-from-groundtruth  oracle: track with the rendered subject's own body (groundtruth.bvh)\n"
		     "  --budget          also measure the error budget (evidence floor, model floor; summary.json)\n"
		     "  --blob-errors     per blob: fitted (evidence in the loop) and estimated blob centres against\n"
		     "                    the true ones (groundtruth.bvh)\n"
		     "  --oracle-evidence oracle: while tracking, the blob fit starts from the true pose's blobs\n"
		     "  --quiet           only the summary line (and warnings, errors)\n");
}

int runTrackChecked(int argc, char **argv)
{
	TrackRunOptions opt;
	std::string recording, outDir;
	int overlayEvery = 10;
	bool quiet = false, force = false, budget = false;
	ArgReader args("pirouette track", argc, argv);
	if (wantsHelp(argc, argv, 1)) {
		usage(stdout);
		return 0;
	}
	while (args.next()) {
		if (args.is("--model"))
			args.value(opt.modelPath);
		else if (args.is("--out"))
			args.value(outDir);
		else if (args.is("--frames"))
			args.intValue(opt.maxFrames, 1, 100'000'000);
		else if (args.is("--overlay-every"))
			args.intValue(overlayEvery, 0, 100'000'000);
		else if (args.is("--init-from-groundtruth"))
			opt.initFromGroundTruth = true;
		else if (args.is("--init-yaw-offset")) {
			float deg = 0.f;
			args.floatValue(deg, -360.f, 360.f);
			opt.initYawOffsetRad = deg * float(M_PI) / 180.f;
		} else if (args.is("--force-loss")) {
			uint64_t f = 0;
			if (args.u64Value(f))
				opt.forceLossFrames.push_back(f);
		} else if (args.is("--quiet"))
			quiet = true;
		else if (args.is("--force"))
			force = true;
		else if (args.is("--budget"))
			budget = true;
		else if (args.is("--blob-errors"))
			opt.blobErrors = true;
		else if (args.is("--oracle-evidence"))
			opt.oracleEvidence = true;
		else if (args.is("--body-from-groundtruth"))
			opt.bodyFromGroundTruth = true;
		else if (args.is("--calibration")) {
			std::string v, e;
			if (args.value(v) && !parseCalibrationParam(v.c_str(), opt.calibration, &e))
				args.fail(e);
		} else if (!trackerOption(args, opt.tracker) && !args.positional(recording))
			args.unknown();
	}
	if (!args.failed() && (recording.empty() || opt.modelPath.empty() || outDir.empty()))
		args.fail("RECORDING, --model and --out are required");
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette track --help`)\n", args.error().c_str());
		return 2;
	}
	opt.recordingDir = recording;
	opt.verbose = !quiet;
	// --quiet: the summary line and warnings/errors only (PIROUETTE_LOG still wins).
	if (quiet && !getenv("PIROUETTE_LOG"))
		log::setAllLevels(log::Level::Warn);
	TrackOutputOptions out;
	out.force = force;
	out.protectedPaths = { recording, opt.modelPath };
	std::string error;
	// Refused before the run, so a long run is not lost to a bad --out.
	if (!checkOutputTarget(outDir, out, &error)) {
		fprintf(stderr, "pirouette track: %s\n", error.c_str());
		return 2;
	}
	TrackRunResult res;
	if (!runTrackOnRecording(opt, res, &error)) {
		fprintf(stderr, "pirouette track: %s\n", error.c_str());
		return 1;
	}
	if (res.gtIncompleteFrames > 0)
		fprintf(stderr,
			"pirouette track: %s/groundtruth.csv: %d frames miss joints (first: frame %lld) and are not "
			"scored (gt_frames_incomplete in summary.json)\n",
			recording.c_str(), res.gtIncompleteFrames, (long long)res.firstIncompleteFrame);
	if (res.imagesRefused > 0)
		fprintf(stderr,
			"pirouette track: %s: %llu images missing or unreadable (images_refused in summary.json)\n",
			recording.c_str(), (unsigned long long)res.imagesRefused);
	ModelFloorBreakdown floors;
	if (budget) {
		firmware::TrackerBundle bundle;
		if (!bundle.build(opt.modelPath, float(res.fps), opt.tracker, &error) ||
		    !evidenceFloorMm(recording, res.evidenceFloorMm, &error) ||
		    !modelFloorBreakdown(recording, bundle, &res.body, floors, &error)) {
			fprintf(stderr, "pirouette track: --budget: %s\n", error.c_str());
			return 1;
		}
		res.modelFloorMm = floors.freeTracker.meanMm;
	}
	replay::Recording rec;
	out.summaryJson = summaryJson(opt, res);
	if (overlayEvery > 0 && rec.open(recording)) {
		out.overlayFrom = &rec;
		out.overlayEvery = overlayEvery;
	}
	if (!writeTrackOutputs(outDir, res, out, &error)) {
		fprintf(stderr, "pirouette track: %s\n", error.c_str());
		return 1;
	}
	printf("%s\n", summaryLine(opt, res).c_str());
	if (budget)
		printf("error budget: evidence floor %.1f mm, model floor %.1f mm, filter %.1f mm, heading %.1f deg "
		       "(%d frames reversed, longest run %d)\n",
		       res.evidenceFloorMm, res.modelFloorMm, res.meanErrorMm, res.headingMeanDeg, res.reversedFrames,
		       res.longestReversedRun);
	if (budget && (res.calibrationRounds > 0 || opt.bodyFromGroundTruth))
		printf("model floor on the body tracked with at the end: %.1f mm (rendered subject's body: %.1f mm)\n",
		       floors.freeGiven.meanMm, floors.freeTruth.meanMm);
	if (!res.blobErrors.empty()) {
		// Where a limb's error is: the evidence (fit far from the truth) or
		// the filter (estimate far from a fit that is near the truth).
		printf("| blob (segment), %d frames | fit - true mm | estimate - true mm | estimate - fit mm |\n"
		       "|---|---:|---:|---:|\n",
		       res.blobErrorFrames);
		double f = 0, e = 0, d = 0;
		for (const BlobErrorRow &r : res.blobErrors) {
			printf("| %s | %.1f | %.1f | %.1f |\n", body::kSegments[size_t(r.segment)].name, r.fitMm,
			       r.estimateMm, r.estimateToFitMm);
			f += r.fitMm, e += r.estimateMm, d += r.estimateToFitMm;
		}
		const double n = double(res.blobErrors.size());
		printf("| mean | %.1f | %.1f | %.1f |\n", f / n, e / n, d / n);
	}
	if (res.calibrationRounds > 0) {
		printf("visitor calibration: %d rounds, length vs the rendered subject's:", res.calibrationRounds);
		body::BodyModelF truth;
		const bool haveTruth = truthBody(recording, truth);
		for (int g = 0; g < body::kNumScaleGroups; ++g)
			printf(" %s %.3f%s", body::kScaleGroupNames[size_t(g)],
			       haveTruth ? double(body::groupLength(res.body, g) / body::groupLength(truth, g))
					 : double(res.calibrationScales[size_t(g)]),
			       haveTruth ? "" : " (factor)");
		printf("\n");
	}
	return 0;
}

// The CLI boundary: nothing below may end the process with an uncaught
// exception (OpenCV and the standard library throw on bad input).
int runTrack(int argc, char **argv)
{
	try {
		return runTrackChecked(argc, argv);
	} catch (const std::exception &e) {
		fprintf(stderr, "pirouette track: %s\n", e.what());
		return 1;
	}
}

} // namespace

static const Registrar kReg{ { "track", "track a recording offline (poses.csv, poses.bvh, errors, overlays)",
			       runTrack } };

} // namespace pirouette::cli
