// SPDX-License-Identifier: Apache-2.0
#pragma once

// A small synthetic latent model for the tracker core's tests and benchmark:
// a 2-D latent space whose training path is the unit circle, a smooth random
// GP mean over it, K prototypes along the circle (each a Gaussian over [x,
// x_dot] on one arc) and a cyclic first-order PFSA (stay or move on). A
// "true" motion goes round the circle at the prototypes' speed, so a tracker
// with the right dynamics follows it.

#include <cmath>
#include <cstdint>
#include <vector>

#include "pirouette/core/latent_model.h"
#include "pirouette/core/limits.h"
#include "pirouette/core/rng.h"
#include "pirouette/core/tracker.h"

namespace pirouette::core::coretest {

struct SyntheticModel {
	int q = 2, M = 48, D = 41, K = 8;
	int framesPerPrototype = 10;
	float omega = 0.f; // rad per frame on the circle
	std::vector<float> pseudo, weights, outMean, outScale;
	std::vector<float> means, chol;
	std::vector<int32_t> tau;
	std::vector<float> gamma, initial;
	LatentModel model;

	explicit SyntheticModel(int latentDim = 2, int pseudoCount = 48, int prototypes = 8, uint64_t seed = 7)
		: q(latentDim), M(pseudoCount), K(prototypes)
	{
		Rng rng(seed);
		omega = float(2.0 * M_PI / double(K * framesPerPrototype));
		pseudo.resize(size_t(M) * q);
		for (int j = 0; j < M; ++j) {
			const float a = float(2.0 * M_PI * j / M);
			pseudo[size_t(j) * q + 0] = std::cos(a) * (0.8f + 0.4f * rng.uniform());
			pseudo[size_t(j) * q + 1] = std::sin(a) * (0.8f + 0.4f * rng.uniform());
			for (int c = 2; c < q; ++c)
				pseudo[size_t(j) * q + c] = 0.3f * rng.normal();
		}
		weights.resize(size_t(M) * D);
		for (auto &w : weights)
			w = 0.4f * rng.normal();
		outMean.assign(D, 0.f);
		outScale.assign(D, 1.f);
		for (int d = 0; d < D; ++d)
			outMean[d] = 0.1f * rng.normal();
		// exp(q_dot): small rotations only
		for (int d = 38; d < 41; ++d)
			outScale[d] = 0.02f;

		const int dim = 2 * q;
		means.assign(size_t(K) * dim, 0.f);
		chol.assign(size_t(K) * dim * dim, 0.f);
		// Each prototype is the Gaussian fitted to [x, x_dot] samples of its
		// arc (plus a little jitter), as clustering the training path would
		// give: along the arc x and x_dot are strongly correlated.
		for (int k = 0; k < K; ++k) {
			const int S = 64;
			double mu[2 * kMaxLatentDim] = {};
			double C[2 * kMaxLatentDim][2 * kMaxLatentDim] = {};
			std::vector<float> smp(size_t(S) * dim);
			for (int i = 0; i < S; ++i) {
				const double a = (k + (i + 0.5) / S) * 2.0 * M_PI / K;
				float *v = &smp[size_t(i) * dim];
				for (int c = 0; c < dim; ++c)
					v[c] = 0.f;
				const double r = 1.0 + 0.03 * rng.normal();
				v[0] = float(r * std::cos(a));
				v[1] = float(r * std::sin(a));
				v[q + 0] = float(-omega * std::sin(a) * (1.0 + 0.1 * rng.normal()));
				v[q + 1] = float(omega * std::cos(a) * (1.0 + 0.1 * rng.normal()));
				for (int c = 2; c < q; ++c) {
					v[c] = 0.03f * rng.normal();
					v[q + c] = 0.1f * omega * rng.normal();
				}
				for (int c = 0; c < dim; ++c)
					mu[c] += v[c] / S;
			}
			for (int i = 0; i < S; ++i)
				for (int r = 0; r < dim; ++r)
					for (int c = 0; c < dim; ++c)
						C[r][c] += (smp[size_t(i) * dim + r] - mu[r]) *
							   (smp[size_t(i) * dim + c] - mu[c]) / S;
			for (int c = 0; c < dim; ++c)
				C[c][c] += 1e-8 + (c < q ? 1e-4 : 1e-4 * omega * omega);
			float *m = &means[size_t(k) * dim];
			for (int c = 0; c < dim; ++c)
				m[c] = float(mu[c]);
			// Cholesky, lower, row-major.
			float *L = &chol[size_t(k) * dim * dim];
			double Ld[2 * kMaxLatentDim][2 * kMaxLatentDim] = {};
			for (int r = 0; r < dim; ++r)
				for (int c = 0; c <= r; ++c) {
					double v = C[r][c];
					for (int j = 0; j < c; ++j)
						v -= Ld[r][j] * Ld[c][j];
					Ld[r][c] = r == c ? std::sqrt(v) : v / Ld[c][c];
					L[size_t(r) * dim + c] = float(Ld[r][c]);
				}
		}
		tau.assign(size_t(K) * K, -1);
		gamma.assign(size_t(K) * K, 0.f);
		initial.assign(K, 1.f / float(K));
		const float stay = 1.f - 1.f / float(framesPerPrototype);
		for (int k = 0; k < K; ++k) {
			const int n = (k + 1) % K;
			tau[size_t(k) * K + k] = k;
			tau[size_t(k) * K + n] = n;
			gamma[size_t(k) * K + k] = stay;
			gamma[size_t(k) * K + n] = 1.f - stay;
		}
		model.gp.latentDim = q;
		model.gp.pseudoCount = M;
		model.gp.featureDim = D;
		model.gp.pseudoInputs = pseudo.data();
		model.gp.meanWeights = weights.data();
		model.gp.alphaRbf = 1.f;
		model.gp.gamma = 4.f;
		model.gp.alphaBias = 0.05f;
		model.gp.outputMean = outMean.data();
		model.gp.outputScale = outScale.data();
		model.prototypes.count = K;
		model.prototypes.dim = dim;
		model.prototypes.means = means.data();
		model.prototypes.chol = chol.data();
		model.pfsa.states = K;
		model.pfsa.symbols = K;
		model.pfsa.tau = tau.data();
		model.pfsa.gamma = gamma.data();
		model.pfsa.initial = initial.data();
	}

	// The latent point of the true motion at frame t.
	void truthLatent(int t, float phase0, float *x) const
	{
		const float a = phase0 + omega * float(t);
		x[0] = std::cos(a);
		x[1] = std::sin(a);
		for (int c = 2; c < q; ++c)
			x[c] = 0.f;
	}
};

// Divergence = sum of squared joint-angle differences / sigma^2 + squared root
// distance / sigmaPos^2 against a known target pose.
class TargetPoseScorer : public Scorer
{
public:
	Pose target;
	float sigmaRad = 0.1f;
	float sigmaPosMm = 50.f;

	Status score(const PoseBatch &b, float *divergence) override
	{
		for (int i = 0; i < b.count; ++i) {
			const float *a = b.jointAngles + size_t(i) * b.jointAngleCount;
			float d = 0.f;
			for (int j = 0; j < b.jointAngleCount; ++j) {
				const float e = a[j] - target.jointAngles[j];
				d += e * e;
			}
			d /= sigmaRad * sigmaRad;
			const float *p = b.rootPos + size_t(i) * 3;
			float dp = 0.f;
			for (int c = 0; c < 3; ++c)
				dp += (p[c] - target.rootPos[c]) * (p[c] - target.rootPos[c]);
			divergence[i] = d + dp / (sigmaPosMm * sigmaPosMm);
		}
		return Status::ok();
	}
};

} // namespace pirouette::core::coretest
