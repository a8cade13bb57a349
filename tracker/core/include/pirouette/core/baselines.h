// SPDX-License-Identifier: Apache-2.0
#pragma once

// The comparison trackers of §7, on the same PoseTracker interface and the
// same likelihood (Scorer) as ours:
//   (a) BC-GPLVM latent space + first-order Markov model (FOMM) instead of
//       the VLMM: FirstOrderModel + LatentParticleFilter.
//   (b) VLMM propagation in the full pose space (Caillette et al. 2005):
//       PoseSpaceVlmmFilter.
//   (c) Annealed particle filter in the full pose space (Deutscher et al.
//       2000), 5 layers by default: AnnealedParticleFilter::init(J, ...).
//   (d) Annealed particle filter in the BC-GPLVM latent space (Fig. 3's
//       middle row, 5 layers x 500 particles): the same class,
//       AnnealedParticleFilter::init(model, ...).

#include <cstdint>
#include <vector>

#include "pirouette/common/status.h"
#include "pirouette/core/gp_mean.h"
#include "pirouette/core/latent_model.h"
#include "pirouette/core/particle_filter.h"
#include "pirouette/core/rng.h"
#include "pirouette/core/tracker.h"

namespace pirouette::core {

// (a) Owns the first-order chain derived from the model's VLMM
// (deriveFirstOrderChain) and a LatentModel that uses it.
struct FirstOrderModel {
	std::vector<int32_t> tau;
	std::vector<float> gamma, initial;
	LatentModel model;
	Status build(const LatentModel &vlmmModel);
};

struct PoseSpaceConfig {
	int particles = 500;
	float lambda = 0.2f;
	float rootPosSigmaMm = 15.f;
	float rootRotSigmaRad = 0.02f;
	float weightPower = 1.f;
	float weightEps = 1e-3f;
	int predictedPoses = 4;        // handed to the evidence stage (<= kMaxPredictedPoses)
	int samplesPerPrototype = 400; // Monte-Carlo samples to move a prototype into pose space
	float thetaVarFloor = 1e-4f;   // rad^2, keeps the pose-space Gaussians SPD
	bool clampToLimits = true;     // the body model's joint limits
	uint64_t seed = 1;
};

// (b) VLMM dynamics in the full pose space [theta, theta_dot] (38-D): the
// same PFSA drives the same prototype labels, but each prototype is a
// Gaussian over joint angles and their per-frame velocities, and the
// particles live in that space (no latent constraint: nothing keeps a
// particle on the manifold of plausible poses, which is §7's point). Caillette
// et al. clustered the pose space directly; we obtain the pose-space
// prototypes by pushing each latent prototype through the GP mean
// (Monte-Carlo: samples of [x, x_dot] -> [theta(x), theta_dot(x)], sample mean
// and covariance), so both trackers share the same segmentation of the
// motion and differ only in where the particles live.
class PoseSpaceVlmmFilter : public ParticleTracker
{
public:
	Status init(const LatentModel &model, const PoseSpaceConfig &config);
	const char *name() const override { return "pose-vlmm"; }
	void reinitialise(const RootHint &hint) override;
	Status predict() override;
	int predictedPoses(Pose *out, int max) const override;
	Status update(Scorer &scorer) override;
	PoseBatch poses() const;

private:
	PrototypeView prototypes() const; // the pose-space prototypes
	void clamp(float *theta) const;

	LatentModel model_{};
	PoseSpaceConfig config_{};
	int J_ = 0, dim_ = 0, K_ = 0;              // p_.state: N x 2J [theta, theta_dot]
	std::vector<float> protoMean_, protoChol_; // K x 2J, K x 2J x 2J
	std::vector<float> joints_, scratch_;      // N x J: theta of each particle
	std::vector<float> labelMass_, maskW_;     // K, N: predictionsByLabel scratch
	Pose predicted_[kMaxPredictedPoses];
	int predictedCount_ = 0;
	void computePredictions();
};

struct AnnealingConfig {
	int particles = 500; // per layer (the paper's Fig. 3: 5 layers x 500)
	int layers = 5;
	float survivalRate = 0.5f;   // alpha_m of Deutscher et al.: target ESS / N per layer
	float thetaSigmaRad = 0.15f; // pose space: diffusion of the first layer, per joint angle
	// Latent space: the first layer's diffusion along each latent dimension,
	// as a multiple of the per-frame latent displacement the motion
	// prototypes expect along it (diffusionSigma()).
	float latentSigmaScale = 1.f;
	float rootPosSigmaMm = 40.f;
	float rootRotSigmaRad = 0.05f;
	bool clampToLimits = true; // pose space: the body model's joint limits
	uint64_t seed = 1;
};

// (c) and (d): annealed particle filtering. Each frame runs `layers` rounds
// of (diffuse, weight with w = exp(-beta_m D), resample), beta_m chosen by
// bisection so that the layer's effective sample size is survivalRate * N,
// and the diffusion shrinking by sqrt(survivalRate) per layer (Deutscher et
// al. 2000, §3). No motion model beyond diffusion.
//   init(J, ...): the particles are joint angles (full pose space, "apf");
//     reinitialise() starts them around setInitialPose().
//   init(model, ...): the particles are latent points x (q-D) and their
//     joint angles the GP mean at x (§4.1), so every particle is a pose of
//     the learnt manifold ("latent-apf"); reinitialise() draws x from the
//     prototypes the PFSA starts in (as ours does), and the diffusion along
//     latent dimension d is diffusionSigma()[d].
// Both share the root's steps and the resampling with ours
// (particle_filter.h, detail::).
class AnnealedParticleFilter : public ParticleTracker
{
public:
	Status init(int jointAngleCount, const AnnealingConfig &config);
	Status init(const LatentModel &model, const AnnealingConfig &config);
	const char *name() const override { return latent_ ? "latent-apf" : "apf"; }
	void reinitialise(const RootHint &hint) override;
	// Sets the starting pose of reinitialise() in the pose space (that APF
	// has no prior to draw from; the latent one ignores it).
	void setInitialPose(const Pose &p) { initialPose_ = p; }
	Status predict() override; // nothing: diffusion happens inside the layers
	int predictedPoses(Pose *out, int max) const override;
	Status update(Scorer &scorer) override;
	PoseBatch poses() const;
	bool latentSpace() const { return latent_; }
	// The first layer's diffusion per state dimension: thetaSigmaRad per
	// joint angle, or latentSigmaScale times the per-frame displacement the
	// prototypes expect along each latent dimension d,
	// sqrt(mean_k E_k[(v x_dot_d)^2]) over the K prototypes' x_dot marginals
	// (v: latentVelocityScale).
	const float *diffusionSigma() const { return sigma_.data(); }
	// Particle i's state: J joint angles or q latent values.
	const float *particleState(int i) const { return &p_.state[size_t(i) * size_t(p_.dim)]; }

private:
	Status checkConfig(const AnnealingConfig &config); // sets n_ (setParticleCount)
	void allocate(int stateDim);
	void jointsFromState(int i);
	void diffuse(float scale);
	void resample();

	AnnealingConfig config_{};
	int J_ = 0; // joint angles per particle
	bool latent_ = false;
	// Latent space only: the model, its GP mean (theta outputs), the joint
	// angles of each particle (N x J, resampled with p_) and scratch.
	LatentModel model_{};
	GpMean gp_;
	std::vector<float> joints_, joints2_, draw_, scratch_;
	std::vector<float> sigma_; // per state dimension: the first layer's diffusion
	Pose initialPose_{};
};

// Joint limits of the body model (kDofs), in place on count angles.
void clampJointAngles(float *theta, int count);

} // namespace pirouette::core
