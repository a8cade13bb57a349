// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "pirouette/body/rotation.h"

namespace pirouette::mocap::detail {

// R = R_i(a) R_j(b) R_k(c) with (i, j, k) distinct axes; returns (a, b, c),
// the one of the two Tait-Bryan solutions closest to `prev` (each angle
// unwrapped towards prev), so sequences stay continuous.
inline Eigen::Vector3d eulerDecompose(const Eigen::Matrix3d &r, int i, int j, int k, const Eigen::Vector3d &prev)
{
	const double e = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0; // cyclic order (XYZ, YZX, ZXY)
	const double sb = std::clamp(e * r(i, k), -1.0, 1.0);
	Eigen::Vector3d s1(std::atan2(-e * r(j, k), r(k, k)), std::asin(sb), std::atan2(-e * r(i, j), r(i, i)));
	Eigen::Vector3d s2(s1[0] + M_PI, M_PI - s1[1], s1[2] + M_PI);
	double d1 = 0, d2 = 0;
	for (int c = 0; c < 3; ++c) {
		s1[c] = body::unwrapAngle(prev[c], s1[c]);
		s2[c] = body::unwrapAngle(prev[c], s2[c]);
		d1 += std::fabs(s1[c] - prev[c]);
		d2 += std::fabs(s2[c] - prev[c]);
	}
	return d1 <= d2 ? s1 : s2;
}

} // namespace pirouette::mocap::detail
