// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>

#include "pirouette/body/body_model.h"
#include "pirouette/common/rig.h"
#include "pirouette/core/tracker.h"

namespace pirouette::core {

// §7's monocular mode: the likelihood from the squared distances between
// given 2-D joint positions (annotations, a file, or an external 2-D
// detector) and the particle's evaluation joints projected into the image:
//   D = sum_j visible_j |proj(FK_j) - u_j|^2 / sigmaPx^2
// fed to the same weight mapping as the blob KL. With a ground-truth root
// (the paper's helped test) setRootOverride() pins every particle's root
// position before projection.
class KeypointScorer : public Scorer
{
public:
	void init(const body::BodyModelF &body, const common::Projector &camera, float sigmaPx = 5.f);
	// Observed pixels of the 15 evaluation joints (kEvalJointNames order);
	// visible[j] = false for joints not given (the paper used 5).
	void setObservation(const std::array<std::array<float, 2>, body::kNumEvalJoints> &px,
			    const std::array<bool, body::kNumEvalJoints> &visible);
	void setRootOverride(const float *rootPosMm); // nullptr: off
	Status score(const PoseBatch &poses, float *divergence) override;

private:
	body::BodyModelF body_{};
	common::Projector cam_{};
	float invSigma2_ = 1.f / 25.f;
	std::array<std::array<float, 2>, body::kNumEvalJoints> px_{};
	std::array<bool, body::kNumEvalJoints> visible_{};
	bool overrideRoot_ = false;
	float root_[3] = {};
};

} // namespace pirouette::core
