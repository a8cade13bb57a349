// SPDX-License-Identifier: Apache-2.0
#pragma once

// The processing step of the frame loop (paper Fig. 1): predict the particles
// (VLMM + local dynamics), hand the predicted appearances to the evidence
// stage as extra initialisations of the blob fit (§6.1), fit, and weight the
// particles against the fitted blobs (§6.2) -- or, when the evidence says the
// track is lost, re-initialise from the VLMM's s (§6.1). Pure: no HAL, no
// clock except the perf clock for stage timings.

#include <array>
#include <atomic>
#include <cstdint>

#include "pirouette/body/body_model.h"
#include "pirouette/common/rig.h"
#include "pirouette/core/blob_scorer.h"
#include "pirouette/core/heading_monitor.h"
#include "pirouette/core/model_fit_monitor.h"
#include "pirouette/core/tracker.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/evidence/evidence.h"

#include "loop.h"
#include "visitor_calibration.h"

namespace pirouette::firmware {

struct PipelineConfig {
	evidence::EvidenceConfig evidence{};
	// The blob fit's arm search (evidence::ArmSearchConfig) on the body's
	// arms: init() sets evidence.fit.armSearch.bones when true.
	bool armSearch = true;
	core::BlobScorerConfig scorer{};
	float colourLearnRate = 0.05f;      // AppearanceModel::updateColours while tracking
	int colourWarmupFrames = 30;        // tracked frames before the colour term is used
	float reinitPosSigmaMm = 150.f;     // root spread on re-initialisation
	float reinitYawSigmaRad = 3.14159f; // unknown heading: nearly uniform
	float rootHeightMm = 950.f;         // pelvis height used when no voxels give one
	// Re-initialisation search (§6.1 "re-initialise"): on a lost frame the
	// fit is retried from the prior's likely poses at this many headings
	// about the vertical; the best fit's heading seeds the particles.
	int searchHeadings = 8;
	float searchYawSigmaRad = 0.3f; // particle spread about the found heading
	// A loss of at most this many frames after a tracked one searches only
	// the last estimate's heading (a subject does not turn round in a
	// fraction of a second; the front/back check still runs after the
	// restart); longer losses search every heading. 0: always every heading.
	int searchKeepHeadingFrames = 15;
	// Front/back check (core::HeadingMonitor): a body seen from behind fits
	// the voxels almost as well as seen from the front (the hull of a
	// jumping jack is nearly symmetric), so one frame cannot tell the
	// heading. On checked frames the estimate turned by 180 degrees is
	// fitted too; if over a window of checks its fit quality beats the
	// tracked fit's by more than a margin on average, and the mean log ratio
	// of the turned pose's blob KL against its fit to the estimate's against
	// its own (the particles' likelihood) is below a bound
	// (headingFlipMaxLogRatio, headingSteadyMaxLogRatio), the particles
	// restart at the turned heading.
	// Acquisition phase: every tracked frame for headingCheckFrames frames
	// after every (re)initialisation, margin headingFlipMargin. Steady
	// phase, for the rest of the track: a sliding window of the last
	// headingCheckFrames checks, one every headingCheckPeriod tracked
	// frames, margin headingSteadyMargin (< 0: no steady phase, the check
	// runs only after (re)initialisations); no check for headingHoldoff
	// frames after a turn. headingCheckFrames 0 disables the check.
	int headingCheckFrames = 12;
	float headingFlipMargin = 0.005f;
	float headingFlipMaxLogRatio = 0.3f;
	float headingSteadyMargin = 0.01f;
	float headingSteadyMaxLogRatio = 0.3f;
	// Acquisition phase: turn early, from headingEarlyChecks checks on, when
	// the mean gain so far exceeds headingEarlyMargin (0 checks: off;
	// core::HeadingMonitorConfig::earlyChecks).
	int headingEarlyChecks = 4;
	float headingEarlyMargin = 0.02f;
	// The turned hypothesis is fitted from 180 degrees and 180 -+ this
	// (the best of the three fits is compared); 0: 180 degrees only.
	float headingTurnSpreadRad = 0.785f;
	// Out-of-model flag (core::ModelFitMonitor): hal::kPoseOutOfModel and
	// the confidence times modelFit.flaggedConfidence while the estimate's
	// blob-shape KL, with lost frames counted as far off, stays high over a
	// window (the bit is also set on lost frames while flagged). window 0
	// disables it.
	core::ModelFitMonitorConfig modelFit{};
	int headingCheckPeriod = 1;
	int headingHoldoff = 12;
	// Visitor calibration (visitor_calibration.h): the visitor's segment
	// lengths from the first seconds of tracking.
	VisitorCalibrationConfig calibration{};
};

// Counters of the tracking state machine.
struct PipelineCounters {
	uint64_t learningFrames = 0;
	uint64_t trackedFrames = 0;
	uint64_t lostFrames = 0;
	uint64_t noDataFrames = 0;
	uint64_t reinitialisations = 0;
	uint64_t reacquisitions = 0;      // lost -> tracking transitions
	uint64_t reacquisitionFrames = 0; // sum over reacquisitions of the frames spent lost
	uint64_t lastReacquisitionFrames = 0;
	uint64_t headingFlips = 0;       // front/back check: restarts at the turned heading
	uint64_t headingLateFlips = 0;   // ... of them in the steady phase (a reversal noticed later)
	uint64_t headingChecks = 0;      // frames fitted from the turned estimate
	uint64_t outOfModelFrames = 0;   // tracked frames published with kPoseOutOfModel
	uint64_t backgroundRelearns = 0; // on request, and after autoRelearnFrames of empty scene
};

class TrackingPipeline : public FrameProcessor
{
public:
	// tracker: ours or a baseline, initialised by the caller (not owned).
	// shapes: the appearance blobs (model image), body: the subject.
	Status init(const common::Rig &rig, const body::BodyModelF &body, std::span<const evidence::BlobShape> shapes,
		    core::PoseTracker &tracker, hal::Clock &perfClock, const PipelineConfig &config = {});

	Status process(const FrameInput &in, hal::PoseMessage &out, StageTimes &times) override;

	// Starts (or restarts) the particles around a known root instead of the
	// search, e.g. the ground-truth start of an evaluation run ("tracking
	// from a known initial pose"). The next frame's fit starts from the
	// particles' predicted poses.
	void seed(const core::RootHint &hint);
	// The next frame is handled as lost whatever its fit (the evaluation's
	// forced loss): the heading search runs on its voxels, the particles
	// and the front/back check restart from the search, as after a real
	// loss of the subject.
	void forceLoss() { forceLoss_ = true; }
	// Evaluation oracle (error budget): while tracking, the next frame's fit
	// starts from this mixture alone instead of the tracker's candidates
	// (e.g. the true pose's blobs: what tracking gains from evidence as good
	// as the evidence floor). nullptr = the candidates of §6.1. Not owned;
	// must live until the next process().
	void overrideCandidate(const evidence::BlobMixture *m) { override_ = m; }

	// Background re-learn, from any thread: the next process() starts
	// learning the background afresh (the scene should be empty).
	void requestRelearn() { relearn_.store(true, std::memory_order_relaxed); }
	// Re-learn by itself after this many consecutive frames with an empty
	// scene (no occupied volume); 0 = off.
	void setAutoRelearn(uint64_t emptyFrames) { autoRelearnFrames_ = emptyFrames; }

	evidence::EvidenceState state() const { return ev_.state; }
	const evidence::EvidenceOutput &evidence() const { return ev_; }
	const evidence::EvidenceStage &evidenceStage() const { return stage_; }
	const PipelineCounters &counters() const { return counters_; }
	const core::PoseEstimate &estimate() const { return tracker_->estimate(); }
	// FK of the last estimate (world mm, body::kEvalJointNames order).
	const body::FkResult<float> &lastFk() const { return fk_; }
	const body::BodyModelF &body() const { return body_; }
	const VisitorCalibration &calibration() const { return calibration_; }
	bool tracking() const { return tracking_; }

private:
	void rootHint(core::RootHint &hint) const;
	bool search(core::RootHint &hint);
	void generateFor(const core::Pose &pose, evidence::BlobMixture &out) const;
	void checkHeading();
	void calibrate(); // visitor calibration hook, once per tracked frame

	PipelineConfig config_{};
	body::BodyModelF body_{};
	evidence::AppearanceModel appearance_;
	evidence::EvidenceStage stage_;
	evidence::EvidenceOutput ev_{};
	core::BlobKlScorer scorer_;
	core::PoseTracker *tracker_ = nullptr;
	hal::Clock *perf_ = nullptr;
	int cameras_ = 0;
	bool started_ = false; // background learnt, tracker seeded
	bool tracking_ = false;
	bool blind_ = false; // the particles were last scattered without a heading (no search)
	bool haveEstimate_ = false;
	bool forceLoss_ = false;
	const evidence::BlobMixture *override_ = nullptr;
	uint64_t lostSince_ = 0;
	core::HeadingMonitor heading_;
	core::ModelFitMonitor modelFit_;
	evidence::EvidenceOutput turned_{};
	uint64_t frame_ = 0;
	std::atomic<bool> relearn_{ false };
	uint64_t autoRelearnFrames_ = 0, emptyFrames_ = 0;
	std::array<evidence::ImageView, kMaxCameras> images_{};
	std::array<evidence::BlobMixture, evidence::kMaxCandidates> candidates_{};
	std::array<core::Pose, core::kMaxPredictedPoses> predicted_{};
	body::FkResult<float> fk_{};
	PipelineCounters counters_{};
	VisitorCalibration calibration_;
};

} // namespace pirouette::firmware
