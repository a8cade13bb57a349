// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/resample.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

using namespace pirouette::core;

TEST(Resample, CopiesAreFloorOrCeilOfNw)
{
	Rng rng(1);
	const int n = 1000;
	std::vector<float> w(n);
	double total = 0;
	for (int i = 0; i < n; ++i) {
		w[i] = rng.uniform() * rng.uniform();
		total += w[i];
	}
	for (auto &x : w)
		x = float(x / total);
	for (int rep = 0; rep < 20; ++rep) {
		std::vector<int32_t> idx(n);
		systematicResample(w.data(), n, rng, idx.data());
		std::vector<int> copies(n, 0);
		for (int i = 0; i < n; ++i) {
			ASSERT_GE(idx[i], 0);
			ASSERT_LT(idx[i], n);
			if (i) {
				ASSERT_LE(idx[i - 1], idx[i]); // ordered output
			}
			copies[idx[i]]++;
		}
		for (int i = 0; i < n; ++i) {
			const double expect = n * double(w[i]);
			// floor/ceil up to float rounding of the cumulative sum
			EXPECT_GE(copies[i], std::floor(expect - 1e-3) - 0) << i;
			EXPECT_LE(copies[i], std::ceil(expect + 1e-3)) << i;
		}
	}
}

TEST(Resample, DegenerateWeightPicksOne)
{
	Rng rng(2);
	std::vector<float> w(100, 0.f);
	w[37] = 1.f;
	std::vector<int32_t> idx(100);
	systematicResample(w.data(), 100, rng, idx.data());
	for (int i : idx)
		EXPECT_EQ(i, 37);
	EXPECT_NEAR(effectiveSampleSize(w.data(), 100), 1.f, 1e-6f);
	std::vector<float> u(100, 0.01f);
	EXPECT_NEAR(effectiveSampleSize(u.data(), 100), 100.f, 1e-3f);
}

TEST(Resample, UnbiasedOverManyDraws)
{
	// E[copies of particle i] = N w_i. Systematic resampling gives floor(N w_i)
	// copies plus one with probability frac(N w_i), so over M independent
	// draws the mean count has standard error sqrt(f (1 - f) / M), f the
	// fraction. A resampler whose offset is not uniform on [0, 1/N) (a fixed
	// offset, say) keeps the floor/ceil property but biases the counts by up
	// to 1/2, far outside 5 standard errors at M = 4000.
	Rng rng(3);
	const int n = 64, draws = 4000;
	std::vector<float> w(n);
	double total = 0;
	for (int i = 0; i < n; ++i) {
		w[i] = 0.05f + rng.uniform();
		total += w[i];
	}
	for (auto &x : w)
		x = float(x / total);
	std::vector<double> copies(n, 0.0);
	std::vector<int32_t> idx(n);
	for (int d = 0; d < draws; ++d) {
		systematicResample(w.data(), n, rng, idx.data());
		for (int i = 0; i < n; ++i)
			copies[idx[i]] += 1.0;
	}
	int fractional = 0;
	for (int i = 0; i < n; ++i) {
		const double expect = n * double(w[i]);
		const double f = expect - std::floor(expect);
		fractional += f > 0.1 && f < 0.9;
		const double se = std::sqrt(f * (1.0 - f) / draws);
		EXPECT_NEAR(copies[i] / draws, expect, 5.0 * se + 1e-3) << "particle " << i << ", N w = " << expect;
	}
	ASSERT_GT(fractional, n / 2); // the weights test the offset, not only the floor
}
