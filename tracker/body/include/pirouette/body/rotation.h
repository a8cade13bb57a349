// SPDX-License-Identifier: Apache-2.0
#pragma once

// Rotation helpers shared by the body model, the features of paper §3 and the
// mocap tools. Header-only templates on the scalar (double for learning,
// float for the runtime); no allocation, no exceptions.
//
// Quaternions are Eigen::Quaternion<T> (constructor order w, x, y, z; unit
// norm; q and -q are the same rotation). The exponential map is Grassia 1998,
// "Practical parameterization of rotations using the exponential map" (the
// paper's ref. [10]): a 3-vector v = θ·axis maps to the rotation of angle
// |v| about v/|v|.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pirouette::body {

template<typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template<typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template<typename T>
using Quat = Eigen::Quaternion<T>;

template<typename T>
inline constexpr T kPi = T(3.14159265358979323846);

// exp: rotation vector -> unit quaternion. Uses the Taylor series of
// sin(θ/2)/θ below a small threshold so that v -> 0 is exact and smooth
// (Grassia §3.1), never divides by zero.
template<typename T>
inline Quat<T> expMap(const Vec3<T> &v)
{
	const T theta2 = v.squaredNorm();
	const T theta = std::sqrt(theta2);
	T s; // sin(θ/2)/θ
	if (theta < T(1e-4))
		s = T(0.5) - theta2 / T(48);
	else
		s = std::sin(T(0.5) * theta) / theta;
	return Quat<T>(std::cos(T(0.5) * theta), s * v.x(), s * v.y(), s * v.z());
}

// log: unit quaternion -> rotation vector with |v| in [0, π]. Picks the
// hemisphere w >= 0 first, so q and -q give the same v; uses atan2 so angles
// near π keep full precision (no acos of a number close to 1).
template<typename T>
inline Vec3<T> logMap(Quat<T> q)
{
	if (q.w() < T(0))
		q.coeffs() = -q.coeffs();
	const Vec3<T> u = q.vec();
	const T sinHalf = u.norm();
	if (sinHalf < T(1e-6)) {
		// θ ≈ 2 sin(θ/2) for small θ; exact to O(θ³).
		return T(2) * u / (q.w() > T(0) ? q.w() : T(1));
	}
	const T theta = T(2) * std::atan2(sinHalf, q.w());
	return (theta / sinHalf) * u;
}

// Grassia §4: keep exp-map vectors away from the singular shell |v| = 2π by
// replacing v with the equivalent (|v| - 2π) v/|v| once |v| > π. Returns the
// vector of the same rotation with |v| <= π.
template<typename T>
inline Vec3<T> reparameterize(const Vec3<T> &v)
{
	const T theta = v.norm();
	if (theta <= kPi<T>)
		return v;
	T t = std::fmod(theta, T(2) * kPi<T>);
	if (t > kPi<T>)
		t -= T(2) * kPi<T>;
	return v * (t / theta);
}

// Of the vectors of the rotation v (v + 2πk·axis), the one closest to ref:
// continuity of exp-map sequences across the π shell.
template<typename T>
inline Vec3<T> closestExpMap(const Vec3<T> &v, const Vec3<T> &ref)
{
	const T theta = v.norm();
	if (theta < T(1e-9))
		return v;
	const Vec3<T> axis = v / theta;
	const T k = std::round((axis.dot(ref) - theta) / (T(2) * kPi<T>));
	return axis * (theta + T(2) * kPi<T> * k);
}

// Wraps an angle to (-π, π].
template<typename T>
inline T wrapAngle(T a)
{
	a = std::fmod(a + kPi<T>, T(2) * kPi<T>);
	if (a <= T(0))
		a += T(2) * kPi<T>;
	return a - kPi<T>;
}

// Rotation about a principal axis (0 = X, 1 = Y, 2 = Z) with sign ±1.
template<typename T>
inline Mat3<T> axisRotation(int axis, T angle)
{
	const T c = std::cos(angle), s = std::sin(angle);
	Mat3<T> r = Mat3<T>::Identity();
	const int a = (axis + 1) % 3, b = (axis + 2) % 3;
	r(a, a) = c;
	r(a, b) = -s;
	r(b, a) = s;
	r(b, b) = c;
	return r;
}

// R <- R * Rot(axis, angle) without building the 3x3: only two columns change.
// The FK hot path uses this (one sincos and 12 flops per 1-DOF joint).
template<typename T>
inline void postRotateAxis(Mat3<T> &r, int axis, T c, T s)
{
	const int a = (axis + 1) % 3, b = (axis + 2) % 3;
	const Vec3<T> ca = r.col(a), cb = r.col(b);
	r.col(a) = c * ca + s * cb;
	r.col(b) = c * cb - s * ca;
}

// Spherical linear interpolation, shortest arc, t in [0, 1].
template<typename T>
inline Quat<T> slerpShortest(const Quat<T> &a, Quat<T> b, T t)
{
	if (a.dot(b) < T(0))
		b.coeffs() = -b.coeffs();
	return a.slerp(t, b).normalized();
}

} // namespace pirouette::body
