// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/rng.h"

#include <cmath>

#include <gtest/gtest.h>

using pirouette::core::Rng;

TEST(Rng, SameSeedSameStream)
{
	Rng a(42), b(42), c(43);
	bool differs = false;
	for (int i = 0; i < 1000; ++i) {
		const uint32_t x = a.nextU32();
		EXPECT_EQ(x, b.nextU32());
		differs |= x != c.nextU32();
	}
	EXPECT_TRUE(differs);
}

TEST(Rng, GoldenValuesAreStable)
{
	// Pins the stream to literal values (xoshiro128+ seeded through two
	// splitmix64 steps): a change to the seed expansion, the generator or the
	// float conversions changes every tracking result, and fails here.
	const uint32_t seed1[4] = { 0x47edea62u, 0xb3e6660bu, 0xfe08b43du, 0x6f8bca7du };
	Rng r(1);
	for (uint32_t v : seed1)
		EXPECT_EQ(r.nextU32(), v);
	const uint32_t seed42[4] = { 0x58db51c8u, 0x815c6c29u, 0xec0a8dcfu, 0xa5de31d4u };
	Rng r42(42);
	for (uint32_t v : seed42)
		EXPECT_EQ(r42.nextU32(), v);
	Rng def; // the default seed
	EXPECT_EQ(def.nextU32(), 0xa87dc30cu);
	EXPECT_EQ(def.nextU32(), 0xaf2139cbu);
	// uniform() is the top 24 bits / 2^24: exact.
	const float uniforms[3] = { 0.365208268f, 0.490713835f, 0.18411833f };
	Rng u(7);
	for (float v : uniforms)
		EXPECT_EQ(u.uniform(), v);
	// Box-Muller goes through logf/sinf/cosf: equal to a few ulp.
	const float normals[4] = { -1.41694188f, 0.0827677697f, 1.70172989f, 0.698904812f };
	Rng n(7);
	for (float v : normals)
		EXPECT_NEAR(n.normal(), v, 1e-6f);
	const uint32_t below[5] = { 494, 905, 0, 11, 606 };
	Rng b(9);
	for (uint32_t v : below)
		EXPECT_EQ(b.below(1000), v);
}

TEST(Rng, UniformMoments)
{
	Rng r(3);
	const int n = 200000;
	double s = 0, s2 = 0;
	for (int i = 0; i < n; ++i) {
		const double u = r.uniform();
		ASSERT_GE(u, 0.0);
		ASSERT_LT(u, 1.0);
		s += u;
		s2 += u * u;
	}
	EXPECT_NEAR(s / n, 0.5, 0.005);
	EXPECT_NEAR(s2 / n - (s / n) * (s / n), 1.0 / 12.0, 0.002);
}

TEST(Rng, NormalMoments)
{
	Rng r(5);
	const int n = 200000;
	double s = 0, s2 = 0, s4 = 0;
	for (int i = 0; i < n; ++i) {
		const double x = r.normal();
		ASSERT_TRUE(std::isfinite(x));
		s += x;
		s2 += x * x;
		s4 += x * x * x * x;
	}
	EXPECT_NEAR(s / n, 0.0, 0.01);
	EXPECT_NEAR(s2 / n, 1.0, 0.015);
	EXPECT_NEAR(s4 / n, 3.0, 0.08); // kurtosis of a normal
}

TEST(Rng, DiscreteFollowsWeights)
{
	Rng r(9);
	const float p[4] = { 0.1f, 0.0f, 0.6f, 0.3f };
	int counts[4] = {};
	const int n = 100000;
	for (int i = 0; i < n; ++i) {
		const int k = r.discrete(p, 4);
		ASSERT_GE(k, 0);
		ASSERT_LT(k, 4);
		counts[k]++;
	}
	EXPECT_EQ(counts[1], 0);
	EXPECT_NEAR(counts[0] / double(n), 0.1, 0.01);
	EXPECT_NEAR(counts[2] / double(n), 0.6, 0.01);
	EXPECT_NEAR(counts[3] / double(n), 0.3, 0.01);
	const float none[2] = { 0.f, 0.f };
	EXPECT_EQ(r.discrete(none, 2), -1);
}

TEST(Rng, BelowIsInRange)
{
	Rng r(11);
	int counts[7] = {};
	for (int i = 0; i < 70000; ++i) {
		const uint32_t k = r.below(7);
		ASSERT_LT(k, 7u);
		counts[k]++;
	}
	for (int c : counts)
		EXPECT_NEAR(c, 10000, 500);
}
