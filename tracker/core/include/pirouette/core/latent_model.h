// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/common/status.h"

namespace pirouette::core {

// The narrow view of the learnt model the tracker core runs on: non-owning
// spans, filled from the model image's ModelView (see model_adapter.h) or, in
// tests, from synthetic arrays. Everything is row-major float32.

// Sparse GP mean predictor (paper §4.1, kernel of eq. (2)):
//   m(x) = sum_j k(x, u_j) W_j,  k(x, u) = alphaRbf exp(-gamma/2 |x - u|^2) + alphaBias
//   y    = m(x) * outputScale + outputMean   (undoing the training-time centring/scaling)
struct GpPredictorView {
	int latentDim = 0;                   // q
	int pseudoCount = 0;                 // M
	int featureDim = 0;                  // D
	const float *pseudoInputs = nullptr; // M x q
	const float *meanWeights = nullptr;  // M x D
	float alphaRbf = 1.f;
	float gamma = 1.f;
	float alphaBias = 0.f;
	const float *outputMean = nullptr;  // D, may be null (= 0)
	const float *outputScale = nullptr; // D, may be null (= 1)
	// Predictive variance (scaled units), when the image has it:
	//   var(x) = alphaRbf + alphaBias + 1/beta - k(x, U) V k(U, x)
	// with V the M x M variance matrix (model::ModelData::varianceMatrix).
	const float *varianceMatrix = nullptr; // M x M, may be null (no variance)
	float beta = 0.f;                      // noise precision (0: noise left out)
};

// Motion prototypes (§5.1): Gaussians in the augmented latent space [x, x_dot],
// dimension 2q, with lower Cholesky factors for sampling.
struct PrototypeView {
	int count = 0;                // K
	int dim = 0;                  // 2q
	const float *means = nullptr; // K x dim
	const float *chol = nullptr;  // K x dim x dim, lower-triangular L, cov = L L^T
};

// The VLMM as a PFSA M = (Q, K, tau, gamma, s) (§5.2).
struct PfsaView {
	int states = 0;                 // |Q|
	int symbols = 0;                // |K| (== prototypes)
	const int32_t *tau = nullptr;   // Q x K next state; -1 where undefined
	const float *gamma = nullptr;   // Q x K output probabilities
	const float *initial = nullptr; // Q, the distribution s over initial states
};

// Where the pieces of the feature vector y = [theta, theta_dot, exp(q_dot)]
// (§3) sit in the GP output.
struct FeatureLayout {
	int thetaOffset = 0;
	int thetaCount = 19;
	int thetaDotOffset = 19; // used by the pose-space baseline only
	int expMapOffset = 38;   // 3 values
	// Multiplies the velocity features (theta_dot, exp(q_dot)) into one
	// tracking frame's change: 1 when the features are per frame, 1/fps when
	// they are per second (the body library's convention, features.h).
	float expMapScale = 1.f;
};

struct LatentModel {
	GpPredictorView gp;
	PrototypeView prototypes;
	PfsaView pfsa;
	FeatureLayout layout;
	// Multiplies x_dot into latent units per tracking frame in §5.4's
	// x_t = x_{t-1} + x_dot_t (1 when the prototypes' velocities are per frame).
	float latentVelocityScale = 1.f;
};

// Checks every dimension against the compile-time maxima and the views
// against each other. The message names the offending quantity.
Status validate(const LatentModel &model);

} // namespace pirouette::core
