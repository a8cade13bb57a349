// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cmath>
#include <cstdint>

namespace pirouette::core {

// Seeded, fast, reproducible generator for the particle filter hot path.
// xoshiro128+ (Blackman & Vigna): 128-bit state, 4 ops per draw; its weak low
// bits do not matter because floats take the top 24 bits. Normals come from
// Box-Muller in pairs (one log, one sqrt, one sincos per two normals), which is
// exact (no tables, unlike a Ziggurat) and fast enough: the filter draws
// ~30 normals per particle per frame. Identical seeds give identical streams
// on every platform (no libm-dependent state; normals depend on libm only
// through logf/sinf/cosf, which are correctly rounded enough for tracking).
class Rng
{
public:
	explicit Rng(uint64_t seed = 0x9e3779b97f4a7c15ull) { reseed(seed); }

	void reseed(uint64_t seed)
	{
		// splitmix64 expands the seed so that nearby seeds give unrelated streams.
		for (int i = 0; i < 2; ++i) {
			uint64_t z = (seed += 0x9e3779b97f4a7c15ull);
			z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
			z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
			z ^= z >> 31;
			s_[2 * i] = uint32_t(z);
			s_[2 * i + 1] = uint32_t(z >> 32);
		}
		if (!(s_[0] | s_[1] | s_[2] | s_[3]))
			s_[0] = 1; // the all-zero state is a fixed point
		haveSpare_ = false;
	}

	uint32_t nextU32()
	{
		const uint32_t result = s_[0] + s_[3];
		const uint32_t t = s_[1] << 9;
		s_[2] ^= s_[0];
		s_[3] ^= s_[1];
		s_[1] ^= s_[2];
		s_[0] ^= s_[3];
		s_[2] ^= t;
		s_[3] = (s_[3] << 11) | (s_[3] >> 21);
		return result;
	}

	// Uniform in [0, 1).
	float uniform() { return float(nextU32() >> 8) * (1.0f / 16777216.0f); }
	// Uniform in (0, 1]: safe for log().
	float uniformOpen() { return float((nextU32() >> 8) + 1) * (1.0f / 16777216.0f); }

	// Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < n / 2^32).
	uint32_t below(uint32_t n) { return uint32_t((uint64_t(nextU32()) * n) >> 32); }

	// Standard normal.
	float normal()
	{
		if (haveSpare_) {
			haveSpare_ = false;
			return spare_;
		}
		const float r = std::sqrt(-2.0f * std::log(uniformOpen()));
		const float phi = 6.2831853071795865f * uniform();
		spare_ = r * std::sin(phi);
		haveSpare_ = true;
		return r * std::cos(phi);
	}

	void normals(float *out, int n)
	{
		for (int i = 0; i < n; ++i)
			out[i] = normal();
	}

	// Draws an index from an unnormalised discrete distribution p[0..n).
	// Returns n - 1 when rounding leaves the draw past the end; -1 when the
	// total mass is not positive.
	int discrete(const float *p, int n)
	{
		float total = 0.f;
		for (int i = 0; i < n; ++i)
			total += p[i];
		if (!(total > 0.f))
			return -1;
		float u = uniform() * total;
		int last = -1;
		for (int i = 0; i < n; ++i) {
			if (p[i] <= 0.f)
				continue;
			last = i;
			if (u < p[i])
				return i;
			u -= p[i];
		}
		return last;
	}

private:
	uint32_t s_[4];
	float spare_ = 0.f;
	bool haveSpare_ = false;
};

} // namespace pirouette::core
