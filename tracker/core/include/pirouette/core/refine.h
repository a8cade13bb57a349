// SPDX-License-Identifier: Apache-2.0
#pragma once

// Local refinement of the best particles (docs/results.md "Tracker pipeline"):
// after a frame's particles are scored, the few with the smallest divergence
// take some descent steps on ln D_KL(F || G) (eq. (6), the blob KL, with the
// per-blob closed form of eq. (7) as in kl.h) over their latent point x (the
// pose theta = GP mean at x, eq. (2)), root position and heading (yaw about
// the vertical). The particle filter alone moves by random proposals; the
// likelihood is sharp (weights ∝ D^-3) and the latent space smooth, so a few
// deterministic steps from the best proposals reach poses the proposals
// would need many more particles to hit.
//
// Each step: the gradient of f = ln(D + eps) by forward differences in
// scaled coordinates (latent dims scaled by the pseudo-inputs' spread, the
// root position in mm, the yaw in rad, each by its own scale), then a move
// of `stepScale` scaled units against it, halved until f decreases (at most
// `backtracks` times; no decrease: the particle keeps its last point). The
// parameter count is q + 4, so a step costs q + 5 to q + 5 + backtracks
// scorer calls of one pose. Allocation-free after init().

#include "pirouette/common/status.h"
#include "pirouette/core/gp_mean.h"
#include "pirouette/core/latent_model.h"
#include "pirouette/core/tracker.h"

namespace pirouette::core {

struct RefineConfig {
	// 64 x 4: the most refinement inside the frame budget, chosen on the
	// suite's tuning split (docs/decisions.md "Refinement of 64 particles
	// x 4 steps").
	int particles = 64;        // best particles refined per frame (0: off)
	int iterations = 4;        // descent steps per refined particle
	float latentScale = 0.05f; // latent unit scale, times the pseudo-inputs' per-dim sd
	float posScaleMm = 20.f;   // root position scale
	float yawScaleRad = 0.05f; // heading scale
	float stepScale = 1.f;     // first trial move, in scaled units (the gradient's direction)
	float diffScale = 0.05f;   // forward-difference step, in scaled units
	int backtracks = 3;        // halvings of a move that does not decrease f
	float eps = 1e-3f;         // f = ln(D + eps)
};

// One particle's refinable state, pointing into the filter's arrays.
struct RefineParticle {
	float *x = nullptr;      // q latent values (x_dot is left alone)
	float *quat = nullptr;   // root orientation w, x, y, z
	float *pos = nullptr;    // root position, mm
	float *joints = nullptr; // the pose's joint angles (GP mean at x), rewritten
	float divergence = 0.f;  // in: the particle's scored divergence; out: after refinement
};

class LocalRefiner
{
public:
	static constexpr int kMaxRefined = 64;
	static constexpr int kMaxParams = kMaxLatentDim + 4;

	Status init(const LatentModel &model, const RefineConfig &config);
	const RefineConfig &config() const { return config_; }
	void setConfig(const RefineConfig &c); // clamps particles to kMaxRefined
	bool enabled() const { return initialised_ && config_.particles > 0; }
	int latentDim() const { return q_; }
	int jointCount() const { return joints_; }

	// Refines p in place against scorer (its evidence set by the caller).
	// Returns the scorer calls made (0 on a scorer error: p unchanged).
	int refine(Scorer &scorer, RefineParticle &p);

	// Indices of the `count` smallest finite divergences of d (n entries),
	// smallest first, into out (at most kMaxRefined). Returns the count.
	static int selectBest(const float *d, int n, int count, int *out);

	// The refined objective's gradient at p, in the parameters' own units
	// (latent, mm, rad; q + 4 values), by forward differences (for tests).
	bool gradient(Scorer &scorer, const RefineParticle &p, float *grad);

private:
	// f at the particle's point moved by u (scaled units, q + 4 values).
	float evaluate(Scorer &scorer, const RefineParticle &p, const float *u, bool &ok);
	void apply(const RefineParticle &p, const float *u, Pose &out) const;

	RefineConfig config_{};
	GpMean gp_;
	int q_ = 0, joints_ = 0;
	bool initialised_ = false;
	float latentSd_[kMaxLatentDim] = {};
	float scale_[kMaxParams] = {};
	Pose pose_{};
};

} // namespace pirouette::core
