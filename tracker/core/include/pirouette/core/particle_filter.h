// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <vector>

#include "pirouette/common/status.h"
#include "pirouette/core/gp_mean.h"
#include "pirouette/core/latent_model.h"
#include "pirouette/core/refine.h"
#include "pirouette/core/rng.h"
#include "pirouette/core/tracker.h"

namespace pirouette::core {

struct FilterConfig {
	int particles = 500;
	float lambda = 0.2f; // §5.4 noise scale on the prototype covariance
	float rootPosSigmaMm =
		30.f; // per-frame random walk of the root position (15 lagged the jumps: docs/results.md)
	float rootRotSigmaRad = 0.02f; // per-frame random rotation of the root (each axis)
	// See divergenceToWeights(); 1 = the paper's literal rule. 3 measured
	// better on sim recordings (jumping jacks, sim4: mean error 111 -> 91
	// mm, docs/results.md): at 1 the weights are too flat to follow the
	// fast phases of the motion.
	float weightPower = 3.f;
	float weightEps = 1e-3f;
	float resampleEssRatio = 1.f; // resample when ESS < ratio * N; 1 = every frame (SIR)
	int predictedPoses = 4;       // handed to the evidence stage (<= kMaxPredictedPoses)
	// On a prototype switch k -> k' the paper draws a new state from k'
	// (switchKeepGate = 0). With a gate g > 0 a particle whose x is within
	// Mahalanobis distance g of k''s x-marginal keeps x and draws only x_dot,
	// from k' conditioned on x (exact, through the Cholesky factor's blocks):
	// it has drifted into k' by local dynamics, and redrawing x would throw
	// that away. See docs/results.md for the effect.
	float switchKeepGate = 0.f;
	// Local refinement of the best particles after scoring (refine.h;
	// refine.particles = 0: off).
	RefineConfig refine{};
	uint64_t seed = 1;
};

// The particle filter of §5.3 in the BC-GPLVM latent space with VLMM global
// dynamics and §5.4 local dynamics. Each particle holds [x, x_dot], the root
// orientation and position, its VLMM state q_t and prototype label k_t.
//
// Memory: init() sizes every array from the model and the config (checked
// against limits.h) and allocates once; predict()/update() never allocate
// (tests/tracker/core/no_alloc_test.cpp). Layout: one contiguous float array
// per field (x, x_dot, root quaternion, root position, joint angles, weights),
// so each pass of the frame streams through a few arrays.
//
// The same class runs baseline (a) of §7 (latent space + first-order Markov
// model): give it a LatentModel whose pfsa is the first-order chain from
// deriveFirstOrderChain().
class LatentParticleFilter : public PoseTracker
{
public:
	Status init(const LatentModel &model, const FilterConfig &config, const char *name = "latent-vlmm");

	const char *name() const override { return name_; }
	void reinitialise(const RootHint &hint) override;
	Status predict() override;
	int predictedPoses(Pose *out, int max) const override;
	Status update(Scorer &scorer) override;
	const PoseEstimate &estimate() const override { return estimate_; }
	const TrackerCounters &counters() const override { return counters_; }
	int particleCount() const override { return n_; }

	// The particles' poses after predict(), as the scorer sees them.
	PoseBatch poses() const;
	const float *weights() const { return weights_.data(); }
	const int32_t *labels() const { return label_.data(); }
	const int32_t *vlmmStates() const { return vlmm_.data(); }
	const float *latent() const { return state_.data(); } // N x 2q: [x, x_dot]
	int latentDim() const { return q_; }
	const FilterConfig &config() const { return config_; }
	void setConfig(const FilterConfig &c); // run-time tunables only (not particles)

private:
	void posesFromLatent(int i);
	void computeEstimate(uint64_t frame);
	void computePredictions();
	void refineBest(Scorer &scorer);

	const char *name_ = "latent-vlmm";
	LatentModel model_{};
	FilterConfig config_{};
	GpMean gp_;
	LocalRefiner refiner_;
	int refineIdx_[LocalRefiner::kMaxRefined] = {};
	Rng rng_;
	int n_ = 0, q_ = 0, dim_ = 0, joints_ = 0;
	bool initialised_ = false;
	bool started_ = false; // reinitialise() called at least once
	uint64_t frame_ = 0;

	// Particle fields (N rows each).
	std::vector<float> state_;    // N x 2q
	std::vector<float> quat_;     // N x 4 (w, x, y, z)
	std::vector<float> pos_;      // N x 3
	std::vector<float> joints_a_; // N x joints
	std::vector<int32_t> vlmm_, label_;
	std::vector<float> weights_, divergence_, maskW_;
	// Double buffers for resampling (swapped, never reallocated).
	std::vector<float> state2_, quat2_, pos2_, joints2_;
	std::vector<int32_t> vlmm2_, label2_;
	std::vector<int32_t> indices_;
	std::vector<float> gpOut_, scratch_;
	std::vector<float> labelMass_; // K

	PoseEstimate estimate_{};
	Pose predicted_[kMaxPredictedPoses];
	int predictedCount_ = 0;
	TrackerCounters counters_{};
};

// Helpers shared with the baselines.
namespace detail {
// Quaternion (w, x, y, z) of the exponential map v (Grassia 1998): rotation by
// |v| about v/|v|, Taylor-expanded near 0.
void expMapToQuat(const float *v, float *q);
// out = a * b (Hamilton product, w first).
void quatMul(const float *a, const float *b, float *out);
void quatNormalise(float *q);
// Multiplies q by a random small rotation (each axis ~ N(0, sigma^2)).
void perturbQuat(float *q, float sigma, Rng &rng);
// Weighted mean pose of the rows of a batch (quaternions sign-aligned to the
// heaviest one, then normalised).
void weightedMeanPose(const PoseBatch &b, const float *w, Pose &out);
// The evidence stage's extra initialisations (§6.1): the weighted mean pose
// of the particles of each of the `max` heaviest prototype labels, heaviest
// first. labelMass (K floats) and maskW (b.count floats) are scratch.
// Returns the number of poses written. Shared by ours and the baselines, so
// every tracker hands the evidence the same kind of predictions.
int predictionsByLabel(const PoseBatch &b, const float *w, const int32_t *label, int K, int max, float *labelMass,
		       float *maskW, Pose *out);
} // namespace detail

} // namespace pirouette::core
