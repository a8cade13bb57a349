// SPDX-License-Identifier: Apache-2.0
#pragma once

// Counter-based randomness: every random decision of the simulator is a pure
// function of (seed, stream, camera, frame), so results do not depend on the
// order in which the caller dequeues cameras, and the same seed gives
// byte-identical output.

#include <cmath>
#include <cstdint>

namespace pirouette::sim {

inline uint64_t splitmix64(uint64_t x)
{
	x += 0x9e3779b97f4a7c15ull;
	x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
	x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
	return x ^ (x >> 31);
}

inline uint64_t hashKey(uint64_t seed, uint64_t stream, uint64_t a = 0, uint64_t b = 0)
{
	return splitmix64(splitmix64(splitmix64(seed ^ (stream * 0x632be59bd9b4e019ull)) ^ a) ^ b);
}

// Uniform in [0, 1).
inline double hashUniform(uint64_t seed, uint64_t stream, uint64_t a = 0, uint64_t b = 0)
{
	return static_cast<double>(hashKey(seed, stream, a, b) >> 11) * (1.0 / 9007199254740992.0);
}

// Standard normal (Box-Muller on two hashed uniforms).
inline double hashGaussian(uint64_t seed, uint64_t stream, uint64_t a = 0, uint64_t b = 0)
{
	const double u1 = hashUniform(seed, stream, a, 2 * b + 1) + 1e-300;
	const double u2 = hashUniform(seed, stream, a, 2 * b + 2);
	return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

} // namespace pirouette::sim
