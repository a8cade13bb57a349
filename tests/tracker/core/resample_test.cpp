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
