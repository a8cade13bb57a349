// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

#include "pirouette/core/rng.h"

namespace pirouette::core {

// Systematic resampling (Kitagawa 1996; Arulampalam et al. 2002, Alg. 2):
// one uniform draw u ~ U[0, 1/N), then the N points u + i/N pick particles
// through the cumulative weights. Chosen over multinomial resampling because
// it is O(N) with a single random number (no sorting, no per-particle draw),
// has the lowest resampling variance of the common schemes (every particle
// with weight w gets floor(N w) or ceil(N w) copies), and its output is
// ordered, which keeps copies of a particle adjacent in memory.
//
// weights: N normalised weights (sum 1, each >= 0). indices: N outputs.
inline void systematicResample(const float *weights, int n, Rng &rng, int32_t *indices)
{
	if (n <= 0)
		return;
	const float step = 1.0f / float(n);
	float u = rng.uniform() * step;
	// Accumulate in double: with thousands of particles the float cumulative
	// sum drifts by more than 1/N near the end.
	double cumulative = weights[0];
	int j = 0;
	for (int i = 0; i < n; ++i) {
		const double target = double(u) + double(i) * double(step);
		while (target > cumulative && j < n - 1)
			cumulative += weights[++j];
		indices[i] = j;
	}
}

// Effective sample size 1 / sum w_i^2 of normalised weights.
inline float effectiveSampleSize(const float *weights, int n)
{
	double s = 0.0;
	for (int i = 0; i < n; ++i)
		s += double(weights[i]) * double(weights[i]);
	return s > 0.0 ? float(1.0 / s) : 0.f;
}

} // namespace pirouette::core
