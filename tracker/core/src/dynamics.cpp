// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/dynamics.h"

#include <cmath>
#include <vector>

#include "pirouette/core/limits.h"

namespace pirouette::core {

namespace {

int32_t sampleRow(const PfsaView &pfsa, int32_t state, Rng &rng)
{
	return rng.discrete(pfsa.gamma + size_t(state) * pfsa.symbols, pfsa.symbols);
}

} // namespace

PfsaStep pfsaStart(const PfsaView &pfsa, Rng &rng)
{
	PfsaStep out;
	out.restarted = true;
	// Bounded retries: a state drawn from s with an empty gamma row is skipped.
	for (int attempt = 0; attempt < 8; ++attempt) {
		const int32_t q0 = rng.discrete(pfsa.initial, pfsa.states);
		if (q0 < 0)
			return out;
		const int32_t k = sampleRow(pfsa, q0, rng);
		if (k < 0)
			continue;
		const int32_t q1 = pfsa.tau[size_t(q0) * pfsa.symbols + k];
		out.symbol = k;
		out.state = q1 >= 0 ? q1 : q0;
		return out;
	}
	return out;
}

PfsaStep pfsaStep(const PfsaView &pfsa, int32_t state, Rng &rng)
{
	if (state >= 0 && state < pfsa.states) {
		const int32_t k = sampleRow(pfsa, state, rng);
		if (k >= 0) {
			const int32_t next = pfsa.tau[size_t(state) * pfsa.symbols + k];
			if (next >= 0) {
				PfsaStep out;
				out.symbol = k;
				out.state = next;
				return out;
			}
		}
	}
	return pfsaStart(pfsa, rng);
}

void sampleFromPrototype(const PrototypeView &protos, int k, Rng &rng, float *out, float *scratch)
{
	const int d = protos.dim;
	const float *mean = protos.means + size_t(k) * d;
	const float *L = protos.chol + size_t(k) * d * d;
	rng.normals(scratch, d);
	for (int r = 0; r < d; ++r) {
		float v = mean[r];
		const float *row = L + size_t(r) * d;
		for (int c = 0; c <= r; ++c)
			v += row[c] * scratch[c];
		out[r] = v;
	}
}

bool switchKeepingPosition(const PrototypeView &protos, int k, float gate, Rng &rng, float *state, float *scratch)
{
	const int d = protos.dim;
	const int q = d / 2;
	const float *mean = protos.means + size_t(k) * d;
	const float *L = protos.chol + size_t(k) * d * d;
	float *z = scratch;
	float m2 = 0.f;
	for (int r = 0; r < q; ++r) {
		float v = state[r] - mean[r];
		const float *row = L + size_t(r) * d;
		for (int c = 0; c < r; ++c)
			v -= row[c] * z[c];
		z[r] = row[r] > 0.f ? v / row[r] : 0.f;
		m2 += z[r] * z[r];
	}
	if (m2 > gate * gate)
		return false;
	for (int r = q; r < d; ++r)
		z[r] = rng.normal();
	for (int r = q; r < d; ++r) {
		float v = mean[r];
		const float *row = L + size_t(r) * d;
		for (int c = 0; c <= r; ++c)
			v += row[c] * z[c];
		state[r] = v;
	}
	return true;
}

void localDynamics(const PrototypeView &protos, int k, float lambda, Rng &rng, float *state, float *scratch,
		   float velScale)
{
	const int d = protos.dim;
	const int q = d / 2;
	const float *L = protos.chol + size_t(k) * d * d;
	float *z = scratch;
	float *noise = scratch + d;
	rng.normals(z, d);
	// [dx, dx_dot] = L z ~ N(0, Sigma_k)
	for (int r = 0; r < d; ++r) {
		float v = 0.f;
		const float *row = L + size_t(r) * d;
		for (int c = 0; c <= r; ++c)
			v += row[c] * z[c];
		noise[r] = v;
	}
	float *x = state;
	float *xdot = state + q;
	for (int c = 0; c < q; ++c) {
		xdot[c] += lambda * noise[q + c];
		x[c] += velScale * xdot[c] + lambda * noise[c];
	}
}

Status deriveFirstOrderChain(const PfsaView &vlmm, int32_t *tauOut, float *gammaOut, float *initialOut)
{
	const int Q = vlmm.states, K = vlmm.symbols;
	if (Q < 1 || K < 1 || !vlmm.tau || !vlmm.gamma || !vlmm.initial)
		return Status::error(-EINVAL, "FOMM: empty PFSA");
	// Stationary distribution pi of the PFSA's state chain by power iteration,
	// with undefined transitions restarting from s (as pfsaStep() does).
	std::vector<double> s(Q), pi(Q), next(Q);
	double sTotal = 0.0;
	for (int q = 0; q < Q; ++q)
		sTotal += vlmm.initial[q];
	if (!(sTotal > 0.0))
		return Status::error(-EINVAL, "FOMM: s has no mass");
	for (int q = 0; q < Q; ++q)
		pi[q] = s[q] = vlmm.initial[q] / sTotal;
	for (int iter = 0; iter < 20000; ++iter) {
		std::fill(next.begin(), next.end(), 0.0);
		for (int q = 0; q < Q; ++q) {
			double rowMass = 0.0;
			for (int k = 0; k < K; ++k)
				rowMass += vlmm.gamma[size_t(q) * K + k];
			double restart = 0.0;
			for (int k = 0; k < K; ++k) {
				const double p = rowMass > 0.0 ? vlmm.gamma[size_t(q) * K + k] / rowMass : 0.0;
				const int32_t t = vlmm.tau[size_t(q) * K + k];
				if (t >= 0)
					next[t] += pi[q] * p;
				else
					restart += pi[q] * p;
			}
			if (!(rowMass > 0.0))
				restart += pi[q];
			for (int r = 0; r < Q; ++r)
				next[r] += restart * s[r];
		}
		// Lazy chain (1/2 stay): same stationary distribution, but power
		// iteration converges for periodic chains too (0 2 0 2 ...).
		double delta = 0.0;
		for (int q = 0; q < Q; ++q) {
			const double v = 0.5 * (pi[q] + next[q]);
			delta += std::fabs(v - pi[q]);
			pi[q] = v;
		}
		if (delta < 1e-12)
			break;
	}
	// P(k, k') = sum_q pi(q) gamma(q, k) gamma(tau(q, k), k')
	std::vector<double> joint(size_t(K) * K, 0.0), first(K, 0.0);
	for (int q = 0; q < Q; ++q) {
		double rowMass = 0.0;
		for (int k = 0; k < K; ++k)
			rowMass += vlmm.gamma[size_t(q) * K + k];
		if (!(rowMass > 0.0))
			continue;
		for (int k = 0; k < K; ++k) {
			const double pk = vlmm.gamma[size_t(q) * K + k] / rowMass;
			first[k] += s[q] * pk;
			const int32_t t = vlmm.tau[size_t(q) * K + k];
			if (t < 0 || pk <= 0.0)
				continue;
			double tMass = 0.0;
			for (int k2 = 0; k2 < K; ++k2)
				tMass += vlmm.gamma[size_t(t) * K + k2];
			if (!(tMass > 0.0))
				continue;
			for (int k2 = 0; k2 < K; ++k2)
				joint[size_t(k) * K + k2] += pi[q] * pk * vlmm.gamma[size_t(t) * K + k2] / tMass;
		}
	}
	for (int k = 0; k < K; ++k) {
		double row = 0.0;
		for (int k2 = 0; k2 < K; ++k2)
			row += joint[size_t(k) * K + k2];
		for (int k2 = 0; k2 < K; ++k2) {
			tauOut[size_t(k) * K + k2] = k2;
			// A prototype never left in the stationary chain stays put.
			gammaOut[size_t(k) * K + k2] =
				row > 0.0 ? float(joint[size_t(k) * K + k2] / row) : (k2 == k ? 1.f : 0.f);
		}
		initialOut[k] = float(first[k]);
	}
	return Status::ok();
}

} // namespace pirouette::core
