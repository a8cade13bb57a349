// SPDX-License-Identifier: Apache-2.0
#include "visitor_calibration.h"

#include <algorithm>

#include "pirouette/common/log.h"

namespace pirouette::firmware {

Status VisitorCalibration::init(const body::BodyModelF &body, std::span<const evidence::BlobShape> shapes,
				const VisitorCalibrationConfig &config)
{
	if (shapes.empty() || shapes.size() > size_t(evidence::kMaxBlobs) ||
	    shapes.size() > size_t(body::BodyCalibrator::kMaxAnchors))
		return Status::error(-E2BIG, "calibration: blob count outside [1, kMaxBlobs]");
	if (config.rounds < 0 || config.framesPerRound < 1 || config.skipFrames < 0)
		return Status::error(-EINVAL, "calibration: need rounds >= 0, framesPerRound >= 1, skipFrames >= 0");
	config_ = config;
	base_ = body_ = body;
	count_ = int(shapes.size());
	std::array<body::CalibrationAnchor, body::BodyCalibrator::kMaxAnchors> anchors{};
	for (int i = 0; i < count_; ++i) {
		const evidence::BlobShape &s = shapes[size_t(i)];
		if (s.bone < 0 || s.bone >= body::kNumSegments)
			return Status::error(-EINVAL, "calibration: blob on a bone the body model does not have");
		baseShapes_[size_t(i)] = shapes_[size_t(i)] = s;
		anchors[size_t(i)].segment = s.bone;
		anchors[size_t(i)].mean = Eigen::Vector3f(s.mean[0], s.mean[1], s.mean[2]);
	}
	scales_.fill(1.f);
	round_ = seen_ = 0;
	return calibrator_.init(body_, { anchors.data(), size_t(count_) }, config_.solver);
}

bool VisitorCalibration::addFrame(const body::Pose<float> &estimate, const evidence::FitResult &fit)
{
	if (round_ >= config_.rounds)
		return false;
	if (++seen_ <= config_.skipFrames || fit.lost || fit.quality < config_.minQuality ||
	    fit.mixture.count != count_)
		return false;
	// Limb and head blobs only: the pelvis and torso blobs sit where the
	// mocap skeleton splits the spine, not where the visitor's size puts them
	// (body_calibration_test), so they say little about lengths.
	std::array<float, evidence::kMaxBlobs> w{};
	for (int i = 0; i < count_; ++i) {
		const int bone = baseShapes_[size_t(i)].bone;
		const bool trunk = bone == body::Pelvis || bone == body::Torso;
		const bool supported =
			fit.mixture.weight[size_t(i)] >= config_.minSupport * baseShapes_[size_t(i)].weight;
		w[size_t(i)] = !trunk && supported ? 1.f : 0.f;
	}
	calibrator_.addFrame(estimate, { fit.mixture.mean.data(), size_t(count_) }, { w.data(), size_t(count_) });
	if (calibrator_.frames() < config_.framesPerRound)
		return false;
	body::Scales k{};
	if (!calibrator_.solve(k))
		return false;
	// The factors are relative to the body the round was tracked with.
	for (int g = 0; g < body::kNumScaleGroups; ++g)
		scales_[size_t(g)] =
			std::clamp(scales_[size_t(g)] * k[size_t(g)], config_.solver.minScale, config_.solver.maxScale);
	body_ = body::scaledBody(base_, scales_);
	// Blobs move with their segment (mean × k) and stretch along its axis
	// (Σ' = S Σ Sᵀ, S = I + (k − 1) u uᵀ, u the segment's direction).
	for (int i = 0; i < count_; ++i) {
		const evidence::BlobShape &b = baseShapes_[size_t(i)];
		evidence::BlobShape &d = shapes_[size_t(i)];
		const float ks = scales_[body::kTipScaleGroup[size_t(b.bone)]];
		const Eigen::Vector3f tip = base_.tip[size_t(b.bone)];
		const Eigen::Vector3f u =
			tip.norm() > 1.f ? Eigen::Vector3f(tip.normalized()) : Eigen::Vector3f::Zero();
		const Eigen::Matrix3f S = Eigen::Matrix3f::Identity() + (ks - 1.f) * u * u.transpose();
		Eigen::Matrix3f C;
		C << b.cov[0], b.cov[1], b.cov[2], b.cov[1], b.cov[3], b.cov[4], b.cov[2], b.cov[4], b.cov[5];
		const Eigen::Matrix3f Cs = S * C * S.transpose();
		for (int c = 0; c < 3; ++c)
			d.mean[c] = ks * b.mean[c];
		d.cov[0] = Cs(0, 0);
		d.cov[1] = Cs(0, 1);
		d.cov[2] = Cs(0, 2);
		d.cov[3] = Cs(1, 1);
		d.cov[4] = Cs(1, 2);
		d.cov[5] = Cs(2, 2);
	}
	PLOG(Tracker, Info,
	     "calibration round %d (%d frames, rms %.1f mm): pelvis %.3f torso %.3f head %.3f upper_arm %.3f "
	     "forearm %.3f hand %.3f thigh %.3f shin %.3f foot %.3f",
	     round_ + 1, calibrator_.frames(), double(calibrator_.rmsResidual(k)), double(scales_[0]),
	     double(scales_[1]), double(scales_[2]), double(scales_[3]), double(scales_[4]), double(scales_[5]),
	     double(scales_[6]), double(scales_[7]), double(scales_[8]));
	round_++;
	calibrator_.setBody(body_);
	calibrator_.reset();
	return true;
}

} // namespace pirouette::firmware
