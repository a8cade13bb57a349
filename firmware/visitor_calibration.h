// SPDX-License-Identifier: Apache-2.0
#pragma once

// Visitor calibration in the frame loop: during the first seconds of
// tracking, the tracked poses and the fitted blobs (the image evidence G)
// feed a body::BodyCalibrator; after each round of frames the segment lengths
// it finds replace the body the particles are scored with and the joints are
// published from, and the blob shapes are stretched with their segments (the
// learnt colours are kept). Allocation-free after init().

#include <array>
#include <span>

#include "pirouette/body/body_model.h"
#include "pirouette/body/calibration.h"
#include "pirouette/common/status.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/evidence/evidence.h"

namespace pirouette::firmware {

struct VisitorCalibrationConfig {
	int rounds = 0;           // 0 disables the calibration (the default: see docs/body-model.md)
	int framesPerRound = 30;  // tracked frames accumulated before each solve
	int skipFrames = 10;      // tracked frames left out after (re)acquisition starts
	float minQuality = 0.8f;  // frames with a poorer fit are left out
	float minSupport = 0.25f; // blobs with β below this share of α are left out
	body::CalibrationConfig solver{};
};

class VisitorCalibration
{
public:
	Status init(const body::BodyModelF &body, std::span<const evidence::BlobShape> shapes,
		    const VisitorCalibrationConfig &config = {});

	// One tracked frame: the estimate (tracked with body()) and this frame's
	// fit. True when a round ended and body() / shapes() changed.
	bool addFrame(const body::Pose<float> &estimate, const evidence::FitResult &fit);

	const body::BodyModelF &body() const { return body_; }
	std::span<const evidence::BlobShape> shapes() const { return { shapes_.data(), size_t(count_) }; }
	const body::Scales &scales() const { return scales_; } // relative to init()'s body
	int roundsDone() const { return round_; }

private:
	VisitorCalibrationConfig config_{};
	body::BodyModelF base_{};
	body::BodyModelF body_{};
	std::array<evidence::BlobShape, evidence::kMaxBlobs> baseShapes_{};
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes_{};
	int count_ = 0;
	body::BodyCalibrator calibrator_;
	body::Scales scales_{};
	int round_ = 0;
	int seen_ = 0; // tracked frames offered
};

} // namespace pirouette::firmware
