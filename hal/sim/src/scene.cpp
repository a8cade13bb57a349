// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/scene.h"

#include <cstring>

namespace pirouette::sim {

Primitive Primitive::capsule(const float *p, const float *q, float radius, const uint8_t *rgb, uint8_t part,
			     bool subject)
{
	Primitive c;
	c.kind = Kind::Capsule;
	memcpy(c.a, p, sizeof(c.a));
	memcpy(c.b, q, sizeof(c.b));
	c.radii[0] = c.radii[1] = c.radii[2] = radius;
	memcpy(c.rgb, rgb, 3);
	c.part = part;
	c.subject = subject;
	return c;
}

Primitive Primitive::ellipsoid(const float *centre, const float *axisRows, const float *radii, const uint8_t *rgb,
			       uint8_t part, bool subject)
{
	Primitive e;
	e.kind = Kind::Ellipsoid;
	memcpy(e.a, centre, sizeof(e.a));
	memcpy(e.b, centre, sizeof(e.b));
	memcpy(e.axes, axisRows, sizeof(e.axes));
	memcpy(e.radii, radii, sizeof(e.radii));
	memcpy(e.rgb, rgb, 3);
	e.part = part;
	e.subject = subject;
	return e;
}

Primitive Primitive::sphere(const float *centre, float radius, const uint8_t *rgb, uint8_t part, bool subject)
{
	static const float kAxes[9] = { 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f };
	const float r[3] = { radius, radius, radius };
	return ellipsoid(centre, kAxes, r, rgb, part, subject);
}

} // namespace pirouette::sim
