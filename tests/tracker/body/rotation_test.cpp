// SPDX-License-Identifier: Apache-2.0
#include "pirouette/body/rotation.h"

#include <random>

#include <gtest/gtest.h>

using namespace pirouette::body;

namespace {

double quatDistance(const Quat<double> &a, const Quat<double> &b)
{
	return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

} // namespace

TEST(ExpMap, RoundTripRandom)
{
	std::mt19937 rng(1);
	std::uniform_real_distribution<double> u(-1, 1);
	for (int i = 0; i < 1000; ++i) {
		Vec3<double> axis(u(rng), u(rng), u(rng));
		axis.normalize();
		const double theta = (u(rng) + 1) * 0.5 * kPi<double>; // [0, π]
		const Vec3<double> v = axis * theta;
		const Quat<double> q = expMap(v);
		EXPECT_NEAR(q.norm(), 1.0, 1e-15);
		EXPECT_LT((logMap(q) - v).norm(), 1e-12) << theta;
		// Same rotation as Eigen's angle-axis.
		EXPECT_LT(quatDistance(q, Quat<double>(Eigen::AngleAxisd(theta, axis))), 1e-14);
	}
}

TEST(ExpMap, SmallAngles)
{
	for (double theta : { 0.0, 1e-12, 1e-9, 1e-6, 1e-5, 9.99e-5, 1e-4, 1.01e-4, 1e-3 }) {
		const Vec3<double> v = Vec3<double>(0.3, -0.5, 0.8).normalized() * theta;
		const Quat<double> q = expMap(v);
		EXPECT_NEAR(q.norm(), 1.0, 1e-15);
		const Vec3<double> back = logMap(q);
		EXPECT_LE((back - v).norm(), 1e-15 + 1e-12 * theta) << theta;
		for (int c = 0; c < 3; ++c)
			EXPECT_TRUE(std::isfinite(back[c]));
	}
	// The float version is finite and accurate at 0 and tiny angles too.
	const Quat<float> qf = expMap(Vec3<float>(1e-7f, 0, 0));
	EXPECT_NEAR(qf.w(), 1.f, 1e-7f);
	EXPECT_NEAR(logMap(qf).x(), 1e-7f, 1e-12f);
	EXPECT_EQ(logMap(Quat<float>::Identity()).norm(), 0.f);
}

TEST(ExpMap, NearPi)
{
	const Vec3<double> axis = Vec3<double>(-0.2, 0.9, 0.4).normalized();
	for (double eps : { 0.0, 1e-12, 1e-9, 1e-6, 1e-3 }) {
		const double theta = kPi<double> - eps;
		const Quat<double> q = expMap<double>(axis * theta);
		EXPECT_LT((logMap(q) - axis * theta).norm(), 1e-9) << eps;
		// -q is the same rotation: log gives the same vector (w >= 0 chosen).
		Quat<double> neg = q;
		neg.coeffs() = -neg.coeffs();
		EXPECT_LT((logMap(neg) - logMap(q)).norm(), 1e-9);
	}
	// Just past π the log flips to the antipodal axis with |v| <= π.
	const Quat<double> past = expMap<double>(axis * (kPi<double> + 1e-3));
	const Vec3<double> v = logMap(past);
	EXPECT_LE(v.norm(), kPi<double> + 1e-12);
	EXPECT_LT((v + axis * (kPi<double> - 1e-3)).norm(), 1e-9);
}

TEST(ExpMap, Reparameterize)
{
	const Vec3<double> axis = Vec3<double>(1, 2, 3).normalized();
	for (double theta : { 0.5, 3.0, 3.5, 6.0, 2 * kPi<double>, 7.0, 20.0 }) {
		const Vec3<double> v = axis * theta;
		const Vec3<double> r = reparameterize(v);
		EXPECT_LE(r.norm(), kPi<double> + 1e-12);
		EXPECT_LT(quatDistance(expMap(r), expMap(v)), 1e-12) << theta;
	}
	// closestExpMap: continuity across the π shell.
	const Vec3<double> ref = axis * 3.1;
	const Vec3<double> wrapped = -axis * (2 * kPi<double> - 3.2); // same rotation as axis*3.2
	const Vec3<double> c = closestExpMap(wrapped, ref);
	EXPECT_LT((c - axis * 3.2).norm(), 1e-12);
}

TEST(Angles, Wrap)
{
	EXPECT_NEAR(wrapAngle(3 * kPi<double>), kPi<double>, 1e-12);
	EXPECT_NEAR(wrapAngle(-kPi<double>), kPi<double>, 1e-12);
	EXPECT_NEAR(wrapAngle(0.5 + 4 * kPi<double>), 0.5, 1e-12);
}

TEST(Axis, PostRotateMatchesMatrixProduct)
{
	Mat3<double> r = Quat<double>(Eigen::AngleAxisd(0.7, Vec3<double>(1, 1, 0).normalized())).toRotationMatrix();
	for (int axis = 0; axis < 3; ++axis) {
		const double a = 0.3 + axis;
		Mat3<double> m = r;
		postRotateAxis(m, axis, std::cos(a), std::sin(a));
		EXPECT_LT((m - r * axisRotation(axis, a)).norm(), 1e-14);
		EXPECT_LT((axisRotation(axis, a) - Eigen::AngleAxisd(a, Vec3<double>::Unit(axis)).toRotationMatrix())
				  .norm(),
			  1e-15);
	}
}

TEST(Slerp, ShortestArc)
{
	const Quat<double> a(Eigen::AngleAxisd(0.2, Vec3<double>::UnitY()));
	Quat<double> b(Eigen::AngleAxisd(0.6, Vec3<double>::UnitY()));
	b.coeffs() = -b.coeffs(); // other hemisphere, same rotation
	const Quat<double> m = slerpShortest(a, b, 0.5);
	EXPECT_LT(quatDistance(m, Quat<double>(Eigen::AngleAxisd(0.4, Vec3<double>::UnitY()))), 1e-12);
}
