// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/core/latent_model.h"
#include "pirouette/core/rng.h"

namespace pirouette::core {

// Global dynamics (§5.3): from VLMM state q, sample the next prototype
// k' ~ gamma(q, .) and move to q' = tau(q, k'). When gamma(q, .) has no mass or
// tau(q, k') is undefined (a context never seen in training), the chain
// restarts from s: q' ~ s, k' ~ gamma(q', .), q' <- tau(q', k'); that is
// counted by the caller through the return value.
struct PfsaStep {
	int32_t symbol = -1;
	int32_t state = -1;
	bool restarted = false;
};
PfsaStep pfsaStep(const PfsaView &pfsa, int32_t state, Rng &rng);

// Draws the initial VLMM state from s and a first step from it.
PfsaStep pfsaStart(const PfsaView &pfsa, Rng &rng);

// out = mean_k + L_k z, z ~ N(0, I): a new augmented state [x, x_dot] drawn
// from prototype k (§5.3, "a new particle state is sampled from the new
// cluster"). scratch: dim floats.
void sampleFromPrototype(const PrototypeView &protos, int k, Rng &rng, float *out, float *scratch);

// Prototype switch that keeps the latent position: with L = [[Lxx, 0],
// [Lvx, Lvv]] the Cholesky factor of prototype k, z_x = Lxx^-1 (x - mu_x) gives
// the x-marginal Mahalanobis distance |z_x|; when |z_x| <= gate, x_dot is drawn
// from k conditioned on x, x_dot = mu_v + Lvx z_x + Lvv z_v (z_v ~ N(0, I)),
// and true is returned. Otherwise nothing changes and false is returned.
// scratch: 2 * dim floats.
bool switchKeepingPosition(const PrototypeView &protos, int k, float gate, Rng &rng, float *state, float *scratch);

// Local dynamics (§5.4) with [dx, dx_dot] ~ N(0, Sigma_k) scaled by lambda:
//   x_dot_t = x_dot_{t-1} + lambda dx_dot
//   x_t     = x_{t-1} + x_dot_t + lambda dx
// (x_dot_t times velScale when velocities are not per frame).
// state: [x (q), x_dot (q)], updated in place. scratch: 2 * dim floats.
void localDynamics(const PrototypeView &protos, int k, float lambda, Rng &rng, float *state, float *scratch,
		   float velScale = 1.f);

// First-order Markov chain over the prototypes, as a PFSA with one state per
// prototype (state k = "the last prototype was k", tau(k, k') = k'), derived
// from a VLMM PFSA under its stationary state distribution pi:
//   P(k, k') = sum_q pi(q) gamma(q, k) gamma(tau(q, k), k'),  P(k' | k) = P(k, k') / P(k)
// and s(k) = sum_q s_vlmm(q) gamma(q, k). This is baseline (a) of §7 (FOMM)
// when the model image carries no FOMM of its own: the same pair statistics
// as the VLMM, without its longer memory. tauOut, gammaOut: K x K,
// initialOut: K (caller-owned). Init-time only (allocates).
Status deriveFirstOrderChain(const PfsaView &vlmm, int32_t *tauOut, float *gammaOut, float *initialOut);

} // namespace pirouette::core
