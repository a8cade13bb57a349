// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the renderer draws: a fixed-capacity list of posed primitives in world
// millimetres (Y up). hal knows nothing of tracking, so the body model's FK
// is done by the caller (firmware/cli/sim.cpp, tests) and handed in here as
// capsules and ellipsoids.

#include <cstdint>

namespace pirouette::sim {

struct Primitive {
	enum class Kind : uint8_t { Ellipsoid, Capsule };
	Kind kind = Kind::Capsule;
	// Ellipsoid: centre; Capsule: segment end a.
	float a[3] = {};
	// Capsule: segment end b (unused for ellipsoids).
	float b[3] = {};
	// Ellipsoid: orthonormal axes as rows (world), and semi-axis lengths mm.
	// Capsule: radius in radii[0].
	float axes[9] = { 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f };
	float radii[3] = { 50.f, 50.f, 50.f };
	uint8_t rgb[3] = { 200, 200, 200 };
	uint8_t part = 0;    // caller's label (body part id); kOccluderPart for occluders
	bool subject = true; // belongs to the subject (counts toward the silhouette mask)
	bool castsShadow = true;

	static constexpr uint8_t kOccluderPart = 255;

	static Primitive capsule(const float *p, const float *q, float radius, const uint8_t *rgb, uint8_t part = 0,
				 bool subject = true);
	// Axes given as three orthonormal row vectors.
	static Primitive ellipsoid(const float *centre, const float *axisRows, const float *radii, const uint8_t *rgb,
				   uint8_t part = 0, bool subject = true);
	static Primitive sphere(const float *centre, float radius, const uint8_t *rgb, uint8_t part = 0,
				bool subject = true);
};

struct Scene {
	static constexpr int kMaxPrimitives = 64;
	Primitive prims[kMaxPrimitives];
	int count = 0;

	void clear() { count = 0; }
	// False (and nothing added) when full.
	bool add(const Primitive &p)
	{
		if (count >= kMaxPrimitives)
			return false;
		prims[count++] = p;
		return true;
	}
};

} // namespace pirouette::sim
