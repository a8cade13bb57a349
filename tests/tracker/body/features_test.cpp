// SPDX-License-Identifier: Apache-2.0
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/body/body.h"

using namespace pirouette::body;

namespace {

// A smooth random motion with a spinning root (a pirouette: > 2π of turn).
std::vector<Pose<double>> motion(int n, double fps)
{
	std::vector<Pose<double>> seq(static_cast<size_t>(n));
	for (int i = 0; i < n; ++i) {
		const double t = i / fps;
		Pose<double> &p = seq[size_t(i)];
		for (int d = 0; d < kNumDof; ++d)
			p.theta[size_t(d)] = 0.8 * std::sin(1.3 * t + d) + 0.1 * d;
		p.root = Quat<double>(Eigen::AngleAxisd(4.0 * t, Vec3<double>::UnitY())) *
			 Quat<double>(Eigen::AngleAxisd(0.3 * std::sin(2 * t), Vec3<double>::UnitX()));
		p.rootPos = Vec3<double>(100 * t, 950, 0);
	}
	return seq;
}

} // namespace

TEST(Features, LayoutAndNames)
{
	EXPECT_EQ(kNumFeatures, 41);
	EXPECT_STREQ(featureName(0), "spine_x");
	EXPECT_STREQ(featureName(kFeatThetaDot), "d_spine_x");
	EXPECT_STREQ(featureName(kFeatRootVel + 2), "root_wz");
	EXPECT_STREQ(featureName(41), "");
}

TEST(Features, RoundTripReproducesSequence)
{
	const double fps = 30;
	const auto seq = motion(300, fps);
	// Forward: y_i from c_{i-1}, c_i; inverse from c_0 and the y's only.
	Pose<double> cur = seq[0];
	double worstQ = 0, worstT = 0;
	for (size_t i = 1; i < seq.size(); ++i) {
		std::array<double, kNumFeatures> y;
		computeFeatures<double>(seq[i - 1], seq[i], fps, y);
		Pose<double> next;
		poseFromFeatures<double>(cur, y, fps, next);
		cur = next;
		worstQ = std::max(worstQ, std::min((cur.root.coeffs() - seq[i].root.coeffs()).norm(),
						   (cur.root.coeffs() + seq[i].root.coeffs()).norm()));
		for (int d = 0; d < kNumDof; ++d)
			worstT = std::max(worstT, std::fabs(cur.theta[size_t(d)] - seq[i].theta[size_t(d)]));
		EXPECT_EQ(cur.rootPos, seq[0].rootPos) << "root position is not a feature";
	}
	EXPECT_EQ(worstT, 0.0);
	EXPECT_LT(worstQ, 1e-12) << "accumulated over 300 frames";
}

TEST(Features, RatesArePerSecond)
{
	// The same motion at 30 and 300 fps gives (nearly) the same velocities.
	const auto a = motion(31, 30), b = motion(301, 300);
	std::array<double, kNumFeatures> ya, yb;
	computeFeatures<double>(a[29], a[30], 30.0, ya);
	computeFeatures<double>(b[299], b[300], 300.0, yb);
	for (int k = kFeatThetaDot; k < kNumFeatures; ++k)
		EXPECT_NEAR(ya[size_t(k)], yb[size_t(k)], 0.1 * (1 + std::fabs(yb[size_t(k)]))) << featureName(k);
	// Root yaw rate: 4 rad/s about the pelvis Y axis (tilted a little).
	EXPECT_NEAR(Vec3<double>(yb[38], yb[39], yb[40]).norm(), 4.0, 0.1);
}

TEST(Features, FloatMatchesDouble)
{
	const auto seq = motion(3, 30);
	std::array<double, kNumFeatures> yd;
	std::array<float, kNumFeatures> yf;
	computeFeatures<double>(seq[1], seq[2], 30.0, yd);
	computeFeatures<float>(seq[1].cast<float>(), seq[2].cast<float>(), 30.f, yf);
	for (int k = 0; k < kNumFeatures; ++k)
		EXPECT_NEAR(yd[size_t(k)], double(yf[size_t(k)]), 1e-3 * (1 + std::fabs(yd[size_t(k)])));
}
