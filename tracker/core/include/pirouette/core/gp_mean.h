// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <vector>

#include "pirouette/common/status.h"
#include "pirouette/core/latent_model.h"
#include "pirouette/core/limits.h"

namespace pirouette::core {

// The GP mean at a latent point, restricted to the outputs the tracker needs
// (joint angles and exp(q_dot): 22 of the 41 features; theta_dot is only used
// in training). init() compacts the weight columns into one contiguous
// M x outputs block so the per-particle loop streams through memory once.
class GpMean
{
public:
	// outputs: indices into the D features, in the order they are wanted.
	Status init(const GpPredictorView &gp, const int *outputs, int outputCount);
	// The model's joint angles only (layout.thetaCount outputs from thetaOffset).
	Status initJointAngles(const LatentModel &model);

	// x: q values; out: outputCount values. Allocation-free.
	void evaluate(const float *x, float *out) const;

	int outputCount() const { return outputs_; }
	int latentDim() const { return q_; }

private:
	int q_ = 0;
	int m_ = 0;
	int outputs_ = 0;
	float alphaRbf_ = 1.f, halfGamma_ = 0.5f, alphaBias_ = 0.f;
	std::vector<float> pseudo_;  // M x q
	std::vector<float> weights_; // M x outputs
	std::vector<float> scale_, offset_;
	std::vector<float> biasOut_; // alphaBias * sum_j W_j, folded out of the loop
};

// The GP's predictive variance at a latent point (scaled feature units,
// shared by every feature; GpPredictorView::varianceMatrix): small near the
// training data, up to alphaRbf + alphaBias + 1/beta far from it (the back-
// constrained GPLVM's "how far from what it was trained on", §4.1).
class GpVariance
{
public:
	// Disabled (available() false, evaluate() NaN) when the view has no
	// variance matrix.
	Status init(const GpPredictorView &gp);
	bool available() const { return m_ > 0; }
	// x: q values. Allocation-free (scratch sized in init()).
	float evaluate(const float *x);

private:
	int q_ = 0;
	int m_ = 0;
	float alphaRbf_ = 1.f, halfGamma_ = 0.5f, prior_ = 1.f, biasK_ = 0.f;
	std::vector<float> pseudo_;   // M x q
	std::vector<float> variance_; // M x M
	std::vector<float> k_;        // M, scratch
};

} // namespace pirouette::core
