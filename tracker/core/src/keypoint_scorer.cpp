// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/keypoint_scorer.h"

#include <cmath>

#include "pirouette/core/blob_scorer.h"

namespace pirouette::core {

void KeypointScorer::init(const body::BodyModelF &body, const common::Projector &camera, float sigmaPx)
{
	body_ = body;
	cam_ = camera;
	invSigma2_ = 1.f / (sigmaPx * sigmaPx);
}

void KeypointScorer::setObservation(const std::array<std::array<float, 2>, body::kNumEvalJoints> &px,
				    const std::array<bool, body::kNumEvalJoints> &visible)
{
	px_ = px;
	visible_ = visible;
}

void KeypointScorer::setRootOverride(const float *p)
{
	overrideRoot_ = p != nullptr;
	if (p)
		for (int c = 0; c < 3; ++c)
			root_[c] = p[c];
}

Status KeypointScorer::score(const PoseBatch &poses, float *divergence)
{
	body::Pose<float> pose;
	body::FkResult<float> fk;
	for (int i = 0; i < poses.count; ++i) {
		poseFromBatch(poses, i, pose);
		if (overrideRoot_)
			pose.rootPos = Eigen::Vector3f(root_[0], root_[1], root_[2]);
		body::forwardKinematics(body_, pose, fk);
		float d = 0.f;
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			if (!visible_[size_t(j)])
				continue;
			const Eigen::Vector3f &w = fk.joints[size_t(j)];
			float u, v;
			if (!cam_.project(w.x(), w.y(), w.z(), u, v)) {
				d = INFINITY; // behind the camera: impossible
				break;
			}
			const float du = u - px_[size_t(j)][0], dv = v - px_[size_t(j)][1];
			d += (du * du + dv * dv) * invSigma2_;
		}
		divergence[i] = d;
	}
	return Status::ok();
}

} // namespace pirouette::core
