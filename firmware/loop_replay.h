// SPDX-License-Identifier: Apache-2.0
#pragma once

// Replay composition root (host): a recording -> replay trigger + cameras ->
// FrameLoop (frame sets, evidence, tracker) -> collected poses, with 3-D
// errors against the recording's ground truth. Used by `pirouette track` and
// `pirouette bench accuracy`.

#include <array>
#include <string>
#include <vector>

#include "pirouette/body/body_model.h"
#include "pirouette/replay/replay.h"

#include "loop.h"
#include "loop_pipeline.h"
#include "roots/trackers.h"

namespace pirouette::cli {

struct TrackRunOptions {
	std::string recordingDir;
	std::string modelPath;
	firmware::TrackerOptions tracker{};
	int maxFrames = 0;                     // 0 = all
	std::vector<uint64_t> forceLossFrames; // recording frames handled as lost (TrackingPipeline::forceLoss)
	// Start from the ground truth's root (pelvis position, heading from the
	// hips) at the first frame with ground truth, instead of the search.
	bool initFromGroundTruth = false;
	float initYawOffsetRad = 0.f; // ... turned by this about the vertical (a reversed start: pi)
	// Oracle (error budget): track with the rendered subject's own body (the
	// recording's groundtruth.bvh retargeted) and default blob shapes from
	// it, in place of the model image's body and blobs.
	bool bodyFromGroundTruth = false;
	// The pipeline's visitor calibration (PipelineConfig::calibration).
	firmware::VisitorCalibrationConfig calibration{};
	// Per blob, on tracked frames with ground truth: the fitted blob centres
	// of the frame's evidence and the estimate's blob centres against the
	// true ones (TrackRunResult::blobErrors; `pirouette track --blob-errors`).
	bool blobErrors = false;
	// Oracle (error budget): while tracking, every frame's blob fit starts
	// from the true pose's blobs (as the evidence floor) instead of the
	// tracker's candidates: the tracking error with evidence as good as the
	// evidence floor.
	bool oracleEvidence = false;
	bool verbose = false;
};

// One blob (body segment) of TrackRunResult::blobErrors, mean over frames, mm.
// true = the true pose's blob on the rendered subject's body (default shapes,
// as the evidence floor); fit = the frame's fitted blob (evidence in the loop,
// started from the tracker's candidates); estimate = the published pose's
// blob on the tracker's body.
struct BlobErrorRow {
	int segment = 0;
	double fitMm = 0.0;           // |fit - true|
	double estimateMm = 0.0;      // |estimate - true|
	double estimateToFitMm = 0.0; // |estimate - fit|
};

struct GroundTruthRow {
	std::array<std::array<double, 3>, body::kNumEvalJoints> joints{};
};

struct TrackedFrame {
	uint64_t frame = 0;
	bool tracked = false;
	bool hasGroundTruth = false;
	bool gtIncomplete = false; // ground truth present for this frame but missing joints: not scored
	bool nonFinite = false;    // the tracker reported non-finite joints: counted as not tracked
	bool outOfModel = false;   // hal::kPoseOutOfModel
	float confidence = 0.f;
	double headingErrorDeg = 0.0; // |yaw of the estimate's hips - the truth's| (tracked frames with ground truth)
	double meanErrorMm = 0.0, maxErrorMm = 0.0;
	std::array<std::array<float, 3>, body::kNumEvalJoints> joints{};
	body::Pose<float> pose;
	GroundTruthRow gt;
};

struct TrackRunResult {
	std::vector<TrackedFrame> frames; // non-background frames, in order
	body::BodyModelF body;            // the body tracked with at the end (after any visitor calibration)
	body::BodyModelF initialBody;     // ... at the start (the model image's, or the oracle's)
	int calibrationRounds = 0;        // visitor calibration rounds done
	body::Scales calibrationScales{}; // their length factors, relative to initialBody
	double fps = 30.0;
	std::string trackerName;
	int particles = 0;
	firmware::LoopCounters loop;
	firmware::PipelineCounters pipeline;
	double wallSeconds = 0.0;
	// Accuracy over frames with ground truth (lost frames count as > 150 mm).
	int gtFrames = 0, trackedGtFrames = 0;
	int lostFrames = 0;         // subject frames (not the flagged empty-scene ones) without a tracked pose
	int gtIncompleteFrames = 0; // frames whose ground truth misses joints (not scored)
	int64_t firstIncompleteFrame = -1;
	int nonFiniteFrames = 0;                    // frames with non-finite tracker output (counted as lost)
	uint64_t imagesRead = 0, imagesRefused = 0; // replay: images decoded / missing or unreadable
	double meanErrorMm = 0.0, medianErrorMm = 0.0, shareOver150 = 0.0;
	// Re-acquisition after each forced loss: frames until the error is < 150 mm again.
	std::vector<int> reacquisitionFrames;
	// Heading (yaw of the left-right hip axis, estimate vs truth), over
	// tracked frames with ground truth: mean |error|, frames reversed (> 90
	// degrees) and the longest run of consecutive reversed frames.
	double headingMeanDeg = 0.0;
	int reversedFrames = 0, longestReversedRun = 0;
	int outOfModelFrames = 0; // frames published with kPoseOutOfModel
	// Error budget (optional, `pirouette track --budget`, the suite): < 0 = not measured.
	double evidenceFloorMm = -1.0, modelFloorMm = -1.0;
	// TrackRunOptions::blobErrors: per blob, over blobErrorFrames frames.
	std::vector<BlobErrorRow> blobErrors;
	int blobErrorFrames = 0;
};

// `name=value` into the visitor calibration's settings (the CLI's
// --calibration): rounds, frames_per_round, skip_frames, min_quality,
// min_support, ridge_mm2, alternations, pose_iterations, pose_prior,
// min_scale, max_scale. False with a message naming the accepted names.
bool parseCalibrationParam(const char *text, firmware::VisitorCalibrationConfig &c, std::string *error);

// Root hint from one ground-truth frame: pelvis position and the heading of
// the hips (the known start of an evaluation run).
core::RootHint hintFromGroundTruth(const body::BodyModelF &body, const replay::GroundTruthFrame &g);

bool runTrackOnRecording(const TrackRunOptions &opt, TrackRunResult &out, std::string *error);

// The evaluation shared by every offline tracking command (track, track2d,
// bench): ground truth of one frame (hasGroundTruth only if all 15 joints are
// present; gtIncomplete if some are missing, counted in gtIncompleteFrames and
// summary.json's gt_frames_incomplete), its mean / max 3-D error (tracked frames with ground truth), and
// the run's accuracy fields (gtFrames .. reacquisitionFrames) from r.frames.
void setGroundTruth(TrackedFrame &t, const replay::GroundTruthFrame &g);
void scoreFrame(TrackedFrame &t);
void summariseAccuracy(TrackRunResult &r, const std::vector<uint64_t> &forceLossFrames);
std::string summaryJson(const TrackRunOptions &opt, const TrackRunResult &r);
// A JSON number, or null when not finite (JSON has no nan).
std::string jsonNumber(double v, const char *format = "%.2f");
// `"error_note":"why",` when the summary's mean error is null, else "".
std::string errorNote(const TrackRunResult &r);
std::string summaryLine(const TrackRunOptions &opt, const TrackRunResult &r);

} // namespace pirouette::cli
