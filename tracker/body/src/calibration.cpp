// SPDX-License-Identifier: Apache-2.0
#include "pirouette/body/calibration.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace pirouette::body {

BodyModelF scaledBody(const BodyModelF &base, const Scales &k)
{
	BodyModelF b = base;
	for (int s = 0; s < kNumSegments; ++s) {
		b.tip[size_t(s)] = k[kTipScaleGroup[size_t(s)]] * base.tip[size_t(s)];
		if (kSegments[size_t(s)].parent >= 0)
			b.offset[size_t(s)] = k[kOffsetScaleGroup[size_t(s)]] * base.offset[size_t(s)];
	}
	// The thorax joint is the neck base (the head's origin): it moves with
	// the head's offset; the others with their segment's extent.
	for (int j = 0; j < kNumEvalJoints; ++j) {
		const uint8_t g = j == JThorax ? kOffsetScaleGroup[Head] : kTipScaleGroup[kEvalJointSegment[size_t(j)]];
		b.jointOffset[size_t(j)] = k[g] * base.jointOffset[size_t(j)];
	}
	return b;
}

float groupLength(const BodyModelF &body, int group)
{
	switch (ScaleGroup(group)) {
	case GPelvis:
		return body.offset[LThigh].norm();
	case GTorso:
		return (body.offset[Torso] + body.offset[Head]).norm();
	case GHead:
		return body.tip[Head].norm();
	case GUpperArm:
		return body.offset[LForearm].norm();
	case GForearm:
		return body.offset[LHand].norm();
	case GHand:
		return body.tip[LHand].norm();
	case GThigh:
		return body.offset[LShin].norm();
	case GShin:
		return body.offset[LFoot].norm();
	case GFoot:
		return body.tip[LFoot].norm();
	}
	return 0.f;
}

Status BodyCalibrator::init(const BodyModelF &body, std::span<const CalibrationAnchor> anchors,
			    const CalibrationConfig &config)
{
	if (anchors.size() < 2 || anchors.size() > size_t(kMaxAnchors))
		return Status::error(-E2BIG, "calibration: anchor count outside [2, kMaxAnchors]");
	for (const CalibrationAnchor &a : anchors)
		if (a.segment < 0 || a.segment >= kNumSegments)
			return Status::error(-EINVAL, "calibration: anchor segment outside the body model");
	if (!(config.ridgeMm2 >= 0.f) || !(config.minScale > 0.f) || !(config.maxScale >= config.minScale))
		return Status::error(-EINVAL, "calibration: need ridgeMm2 >= 0 and 0 < minScale <= maxScale");
	body_ = body;
	config_ = config;
	anchorCount_ = int(anchors.size());
	for (size_t i = 0; i < anchors.size(); ++i)
		anchors_[i] = anchors[i];
	reset();
	return Status::ok();
}

void BodyCalibrator::reset()
{
	ata_.setZero();
	atb_.setZero();
	btb_ = 0.0;
	observations_ = 0.0;
	frames_ = 0;
}

void BodyCalibrator::addFrame(const Pose<float> &pose, std::span<const Eigen::Vector3f> observed,
			      std::span<const float> weight)
{
	if (frames_ >= kMaxFrames)
		return;
	const int n = std::min({ anchorCount_, int(observed.size()), int(weight.size()) });
	Frame &f = stored_[size_t(frames_)];
	f.tracked = f.pose = pose;
	int used = 0;
	for (int i = 0; i < anchorCount_; ++i) {
		f.observed[size_t(i)] = i < n ? observed[size_t(i)] : Eigen::Vector3f::Zero();
		f.weight[size_t(i)] = i < n ? std::max(0.f, weight[size_t(i)]) : 0.f;
		used += f.weight[size_t(i)] > 0.f ? 1 : 0;
	}
	if (used >= 2)
		frames_++;
}

void BodyCalibrator::accumulate(const Frame &f)
{
	const int n = anchorCount_;
	std::array<BoneFrame<float>, kNumSegments> bones;
	boneFrames(body_, f.pose, bones);
	// D_s: origin of segment s relative to the pelvis origin, as a linear
	// function of k (3 x groups); FK order has every parent before its child.
	using MatD = Eigen::Matrix<double, 3, kNumScaleGroups>;
	std::array<MatD, kNumSegments> D;
	D[0].setZero();
	for (int s = 1; s < kNumSegments; ++s) {
		const int p = kSegments[size_t(s)].parent;
		D[size_t(s)] = D[size_t(p)];
		D[size_t(s)].col(kOffsetScaleGroup[size_t(s)]) +=
			(bones[size_t(p)].rotation * body_.offset[size_t(s)]).cast<double>();
	}
	std::array<MatD, kMaxAnchors> A;
	double W = 0.0;
	MatD Abar = MatD::Zero();
	Eigen::Vector3d mbar = Eigen::Vector3d::Zero();
	for (int i = 0; i < n; ++i) {
		const CalibrationAnchor &a = anchors_[size_t(i)];
		const size_t s = size_t(a.segment);
		A[size_t(i)] = D[s];
		A[size_t(i)].col(kTipScaleGroup[s]) += (bones[s].rotation * a.mean).cast<double>();
		const double w = f.weight[size_t(i)];
		W += w;
		Abar += w * A[size_t(i)];
		mbar += w * f.observed[size_t(i)].cast<double>();
	}
	if (W <= 0.0)
		return;
	Abar /= W;
	mbar /= W;
	for (int i = 0; i < n; ++i) {
		const double w = f.weight[size_t(i)];
		if (w <= 0.0)
			continue;
		const MatD a = A[size_t(i)] - Abar;
		const Eigen::Vector3d b = f.observed[size_t(i)].cast<double>() - mbar;
		ata_.noalias() += w * a.transpose() * a;
		atb_.noalias() += w * a.transpose() * b;
		btb_ += w * b.squaredNorm();
		observations_ += w;
	}
}

// Gauss-Newton on [θ, root position, root rotation (world-frame increment)]
// for Σ w_i |μ_i(pose) - m_i|² + Σ_j (c (θ_j - θ_j,tracked))², numeric
// Jacobian (one FK per parameter).
void BodyCalibrator::refinePose(Frame &f, const BodyModelF &body) const
{
	constexpr int kP = kNumDof + 6;
	const int n = anchorCount_;
	auto centres = [&](const Pose<float> &p, std::array<Eigen::Vector3d, kMaxAnchors> &out) {
		std::array<BoneFrame<float>, kNumSegments> bones;
		boneFrames(body, p, bones);
		for (int i = 0; i < n; ++i) {
			const BoneFrame<float> &b = bones[size_t(anchors_[size_t(i)].segment)];
			out[size_t(i)] = (b.rotation * anchors_[size_t(i)].mean + b.origin).cast<double>();
		}
	};
	auto perturbed = [](const Pose<float> &p, int j, float h) {
		Pose<float> q = p;
		if (j < kNumDof)
			q.theta[size_t(j)] += h;
		else if (j < kNumDof + 3)
			q.rootPos[j - kNumDof] += h;
		else {
			Eigen::Vector3f axis = Eigen::Vector3f::Zero();
			axis[j - kNumDof - 3] = 1.f;
			q.root = (Eigen::Quaternionf(Eigen::AngleAxisf(h, axis)) * p.root).normalized();
		}
		return q;
	};
	const double c = config_.posePriorMmPerRad;
	std::array<Eigen::Vector3d, kMaxAnchors> P0, P1;
	std::array<std::array<Eigen::Vector3d, kMaxAnchors>, kP> J;
	for (int it = 0; it < config_.poseIterations; ++it) {
		centres(f.pose, P0);
		for (int j = 0; j < kP; ++j) {
			const float h = (j >= kNumDof && j < kNumDof + 3) ? 1.f : 1e-3f;
			centres(perturbed(f.pose, j, h), P1);
			for (int i = 0; i < n; ++i)
				J[size_t(j)][size_t(i)] = (P1[size_t(i)] - P0[size_t(i)]) / double(h);
		}
		Eigen::Matrix<double, kP, kP> H = Eigen::Matrix<double, kP, kP>::Zero();
		Eigen::Matrix<double, kP, 1> g = Eigen::Matrix<double, kP, 1>::Zero();
		for (int i = 0; i < n; ++i) {
			const double w = f.weight[size_t(i)];
			if (w <= 0.0)
				continue;
			const Eigen::Vector3d r = P0[size_t(i)] - f.observed[size_t(i)].cast<double>();
			for (int a = 0; a < kP; ++a) {
				g[a] += w * J[size_t(a)][size_t(i)].dot(r);
				for (int b = a; b < kP; ++b)
					H(a, b) += w * J[size_t(a)][size_t(i)].dot(J[size_t(b)][size_t(i)]);
			}
		}
		for (int a = 0; a < kP; ++a)
			for (int b = 0; b < a; ++b)
				H(a, b) = H(b, a);
		for (int j = 0; j < kNumDof; ++j) {
			H(j, j) += c * c;
			g[j] += c * c * double(f.pose.theta[size_t(j)] - f.tracked.theta[size_t(j)]);
		}
		for (int j = kNumDof; j < kP; ++j)
			H(j, j) += 1e-6 * (1.0 + H(j, j)); // keeps the root rows regular
		const Eigen::Matrix<double, kP, 1> step = H.ldlt().solve(-g);
		if (!step.allFinite())
			return;
		Pose<float> next = f.pose;
		for (int j = 0; j < kNumDof; ++j)
			next.theta[size_t(j)] += float(step[j]);
		for (int a = 0; a < 3; ++a)
			next.rootPos[a] += float(step[kNumDof + a]);
		const Eigen::Vector3f rot = step.segment<3>(kNumDof + 3).cast<float>();
		if (rot.norm() > 1e-9f)
			next.root = (Eigen::Quaternionf(Eigen::AngleAxisf(rot.norm(), rot.normalized())) * next.root)
					    .normalized();
		f.pose = next;
	}
}

bool BodyCalibrator::solve(Scales &k)
{
	if (frames_ == 0)
		return false;
	k.fill(1.f);
	const int rounds = 1 + std::max(0, config_.alternations);
	for (int round = 0; round < rounds; ++round) {
		// Lengths first from the poses as tracked, then poses and lengths in
		// turn: refining the poses with the unscaled body first bends the
		// joints to make up for the lengths (elbows trade with forearms).
		if (round > 0 && config_.poseIterations > 0) {
			const BodyModelF b = scaledBody(body_, k);
			for (int f = 0; f < frames_; ++f)
				refinePose(stored_[size_t(f)], b);
		}
		ata_.setZero();
		atb_.setZero();
		btb_ = 0.0;
		observations_ = 0.0;
		for (int f = 0; f < frames_; ++f)
			accumulate(stored_[size_t(f)]);
		const double r = double(config_.ridgeMm2) * observations_;
		const MatG M = ata_ + r * MatG::Identity();
		const VecG rhs = atb_ + r * VecG::Ones();
		const VecG x = M.ldlt().solve(rhs);
		for (int g = 0; g < kNumScaleGroups; ++g) {
			const double v = std::isfinite(x[g]) ? x[g] : 1.0;
			k[size_t(g)] = std::clamp(float(v), config_.minScale, config_.maxScale);
		}
	}
	return true;
}

float BodyCalibrator::rmsResidual(const Scales &k) const
{
	if (observations_ <= 0.0)
		return 0.f;
	VecG x;
	for (int g = 0; g < kNumScaleGroups; ++g)
		x[g] = k[size_t(g)];
	// |A k - b|² summed = kᵀ AᵀA k - 2 kᵀ Aᵀb + bᵀb.
	const double e = x.dot(ata_ * x) - 2.0 * x.dot(atb_) + btb_;
	return float(std::sqrt(std::max(0.0, e) / observations_));
}

} // namespace pirouette::body
