// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "pirouette/body/rotation.h"

namespace pirouette::mocap::detail {

// How far `x` lies outside [lo, hi] (0 inside).
inline double outside(double x, double lo, double hi) { return std::max({ 0.0, lo - x, x - hi }); }

// The 2π-equivalent of `a` inside [lo, hi] (the one nearest `ref` if the
// window holds several), else the one nearest the window. A function of the
// angle alone wherever the window is narrower than 2π, so the same pose gets
// the same θ and a DOF cannot wind up whole turns over a clip.
inline double intoWindow(double a, double lo, double hi, double ref)
{
	const double mid = 0.5 * (lo + hi);
	const double base = std::fabs(a - mid) <= M_PI ? a : mid + body::wrapAngle(a - mid); // a itself if it can
	double best = base;
	for (const double cand : { base - 2 * M_PI, base + 2 * M_PI }) {
		const double dc = outside(cand, lo, hi), db = outside(best, lo, hi);
		if (dc < db || (dc == db && std::fabs(cand - ref) < std::fabs(best - ref)))
			best = cand;
	}
	return best;
}

// Below this |cos b| the outer angles of R_i(a) R_j(b) R_k(c) are numerically
// undetermined (atan2 of rounding noise); only a + σc is. 1e-9 rad of b error
// is < 1e-6 mm at a 1 m limb, so the split below keeps FK exact.
inline constexpr double kGimbalCos = 1e-9;

// R = R_i(a) R_j(b) R_k(c) with (i, j, k) distinct axes; returns (a, b, c).
// Of the equivalent solutions (two Tait-Bryan branches (a, b, c) and
// (a + π, π − b, c + π), times 2π shifts of each angle) it returns the one
// inside the windows [lo, hi] (the joint limits); between branches both
// inside, the one with |b| ≤ π/2. So θ is a function of the rotation, not of
// the path that led there. Where neither branch is inside (a pose beyond the
// limits), each angle is taken nearest its window and the branch nearer
// `prev`: choosing the less-outside one there flips by π between frames where
// both are nearly equally outside. At gimbal lock
// (|cos b| < kGimbalCos) only s = a + σc is determined (σ = ±1): the change of
// s since `prev` is split equally between a and c, the minimum-norm step
// that reproduces R.
inline Eigen::Vector3d eulerDecompose(const Eigen::Matrix3d &r, int i, int j, int k, const Eigen::Vector3d &prev,
				      const Eigen::Vector3d &lo, const Eigen::Vector3d &hi)
{
	const double e = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0; // cyclic order (XYZ, YZX, ZXY)
	const double sb = std::clamp(e * r(i, k), -1.0, 1.0);
	const double cb = std::hypot(r(i, i), r(i, j));
	auto windowed = [&](Eigen::Vector3d v, double &cost) {
		cost = 0;
		for (int c = 0; c < 3; ++c) {
			v[c] = intoWindow(v[c], lo[c], hi[c], prev[c]);
			cost += outside(v[c], lo[c], hi[c]);
		}
		return v;
	};
	double cost1 = 0, cost2 = 0;
	if (cb < kGimbalCos) {
		// b = ±π/2: R_j(b) R_k(c) = R_i(σc) R_j(b), so R = R_i(a + σc) R_j(b).
		const double b = sb > 0 ? M_PI / 2 : -M_PI / 2;
		const double sigma = sb > 0 ? e : -e;
		const Eigen::Matrix3d m = r * body::axisRotation(j, -b);
		const double s = std::atan2(e * m(k, j), m(j, j));
		const double ds = body::wrapAngle(s - (prev[0] + sigma * prev[2]));
		return windowed(Eigen::Vector3d(prev[0] + 0.5 * ds, b, prev[2] + sigma * 0.5 * ds), cost1);
	}
	const Eigen::Vector3d s1(std::atan2(-e * r(j, k), r(k, k)), std::atan2(sb, cb),
				 std::atan2(-e * r(i, j), r(i, i)));
	const Eigen::Vector3d w1 = windowed(s1, cost1);
	const Eigen::Vector3d w2 = windowed(Eigen::Vector3d(s1[0] + M_PI, M_PI - s1[1], s1[2] + M_PI), cost2);
	if (cost1 > 0 && cost2 > 0) // outside the limits either way: stay on the branch of `prev`
		return (w2 - prev).cwiseAbs().sum() < (w1 - prev).cwiseAbs().sum() ? w2 : w1;
	return cost2 < cost1 - 1e-12 ? w2 : w1;
}

} // namespace pirouette::mocap::detail
