// SPDX-License-Identifier: Apache-2.0
// The blob fit's arm search (evidence::ArmSearchConfig) on points sampled
// from a known mixture: a body whose left arm is raised sideways while the
// candidate the fit starts from has it hanging, as when the tracker's
// prediction lags a jumping jack. Without the search the hand blob stays
// where the candidate put it (its voxels are out of its reach); with it the
// fit finds the raised arm. No rendering, so it is fast under ASan.

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "pirouette/evidence/evidence.h"

using namespace pirouette;
using namespace pirouette::evidence;

namespace {

// Bones: 0 pelvis, 1 torso, 2 head, 3-5 left upper arm, forearm, hand, 6-8 the right ones.
constexpr int kBones = 9;
constexpr int16_t kLeftArm[3] = { 3, 4, 5 };
constexpr int16_t kRightArm[3] = { 6, 7, 8 };

BlobShape shape(int bone, Eigen::Vector3f mean, Eigen::Vector3f sigma, float weight)
{
	BlobShape s;
	s.bone = bone;
	for (int c = 0; c < 3; ++c)
		s.mean[c] = mean[c];
	s.cov[0] = sigma.x() * sigma.x();
	s.cov[3] = sigma.y() * sigma.y();
	s.cov[5] = sigma.z() * sigma.z();
	s.colour[0] = s.colour[1] = s.colour[2] = 0.5f;
	s.colourVar = 1.f; // colours not learnt: position only
	s.weight = weight;
	return s;
}

std::array<BlobShape, 9> shapes()
{
	// Arms hang along -Y of their bone frames; the subject faces +Z, its left is +X.
	return { shape(0, { 0, 80, 0 }, { 130, 90, 90 }, 0.16f),  shape(1, { 0, 250, 0 }, { 140, 170, 90 }, 0.48f),
		 shape(2, { 0, 110, 0 }, { 70, 90, 80 }, 0.08f),  shape(3, { 0, -150, 0 }, { 40, 90, 40 }, 0.05f),
		 shape(4, { 0, -130, 0 }, { 35, 80, 35 }, 0.04f), shape(5, { 0, -70, 0 }, { 30, 45, 18 }, 0.01f),
		 shape(6, { 0, -150, 0 }, { 40, 90, 40 }, 0.05f), shape(7, { 0, -130, 0 }, { 35, 80, 35 }, 0.04f),
		 shape(8, { 0, -70, 0 }, { 30, 45, 18 }, 0.01f) };
}

// Bone frames with the left arm turned by `leftDeg` and the right one by
// `rightDeg` about the forward axis (+Z), away from the body (abduction).
void bones(float leftDeg, float rightDeg, BoneFrame out[kBones])
{
	out[0].origin = { 0, 950, 0 };
	out[1].origin = { 0, 1050, 0 };
	out[2].origin = { 0, 1500, 0 };
	for (int side = 0; side < 2; ++side) {
		const float deg = side == 0 ? leftDeg : -rightDeg;
		const Eigen::Matrix3f R =
			Eigen::AngleAxisf(deg * float(M_PI / 180.0), Eigen::Vector3f::UnitZ()).toRotationMatrix();
		const int b = side == 0 ? 3 : 6;
		const Eigen::Vector3f shoulder(side == 0 ? 190.f : -190.f, 1430.f, 0.f);
		out[b] = { R, shoulder };
		out[b + 1] = { R, shoulder + R * Eigen::Vector3f(0, -300, 0) };
		out[b + 2] = { R, shoulder + R * Eigen::Vector3f(0, -560, 0) };
	}
}

// Fit points on a 20 mm grid inside every blob's 2-sigma ellipsoid (one
// finest cell each), as the carver's points of a body made of the blobs.
void sample(const BlobMixture &m, FitPoints &fp)
{
	fp.count = 0;
	for (float x = -800; x <= 800; x += 20)
		for (float y = 0; y <= 2000; y += 20)
			for (float z = -400; z <= 400; z += 20) {
				const Eigen::Vector3f p(x, y, z);
				bool inside = false;
				for (int j = 0; j < m.count && !inside; ++j) {
					const Eigen::Vector3f d = p - m.mean[size_t(j)];
					inside = d.dot(m.covInv[size_t(j)] * d) < 4.f;
				}
				if (!inside || fp.count >= fp.capacity)
					continue;
				const size_t i = size_t(fp.count++);
				fp.x[i] = x, fp.y[i] = y, fp.z[i] = z;
				fp.weight[i] = 1.f;
				fp.var[i] = 20.f * 20.f / 12.f;
				fp.r[i] = fp.g[i] = fp.b[i] = 0.5f;
				fp.hasColour[i] = 0.f;
			}
}

struct Case {
	float handErrorMm[2] = {}; // left, right
	int armTurns = 0;
};

Case run(bool search, float trueLeftDeg, float startLeftDeg)
{
	AppearanceModel app;
	const auto s = shapes();
	EXPECT_TRUE(app.init(s, kBones).isOk());
	BoneFrame bt[kBones], bc[kBones];
	bones(trueLeftDeg, 10.f, bt);
	bones(startLeftDeg, 10.f, bc);
	BlobMixture truth, start;
	app.generate(bt, truth);
	app.generate(bc, start);
	FitPoints fp;
	fp.init(20000);
	sample(truth, fp);
	EXPECT_GT(fp.count, 1000);
	EXPECT_LT(fp.count, fp.capacity);
	FitConfig fc;
	if (search)
		for (int k = 0; k < 3; ++k) {
			fc.armSearch.bones[0][k] = kLeftArm[k];
			fc.armSearch.bones[1][k] = kRightArm[k];
		}
	BlobFitter fitter;
	EXPECT_TRUE(fitter.init(fp.capacity, fc).isOk());
	FitResult out;
	EXPECT_TRUE(fitter.fit(fp, { &start, 1 }, out).isOk());
	Case c;
	c.handErrorMm[0] = (out.mixture.mean[5] - truth.mean[5]).norm();
	c.handErrorMm[1] = (out.mixture.mean[8] - truth.mean[8]).norm();
	c.armTurns = out.armTurns;
	return c;
}

} // namespace

// The left arm raised 50 degrees sideways, the candidate's hanging beside
// the torso (its hand ~480 mm from the true one); the right arm as the
// candidate has it.
TEST(ArmSearch, FindsARaisedArmTheCandidateMissed)
{
	const Case off = run(false, 50.f, 0.f);
	const Case on = run(true, 50.f, 0.f);
	printf("left hand error: search off %.1f mm, on %.1f mm (%d arms turned); right hand %.1f / %.1f mm\n",
	       double(off.handErrorMm[0]), double(on.handErrorMm[0]), on.armTurns, double(off.handErrorMm[1]),
	       double(on.handErrorMm[1]));
	EXPECT_GT(off.handErrorMm[0], 200.f);
	EXPECT_LT(on.handErrorMm[0], 30.f);
	EXPECT_EQ(off.armTurns, 0);
	EXPECT_GE(on.armTurns, 1);
	// The right arm was right: the search must not move it away.
	EXPECT_LT(on.handErrorMm[1], 15.f);
}

// A candidate that is already right stays right.
TEST(ArmSearch, KeepsACorrectArm)
{
	const Case on = run(true, 30.f, 30.f);
	printf("candidate right: hand errors %.1f / %.1f mm, %d arms turned\n", double(on.handErrorMm[0]),
	       double(on.handErrorMm[1]), on.armTurns);
	EXPECT_LT(on.handErrorMm[0], 15.f);
	EXPECT_LT(on.handErrorMm[1], 15.f);
}

// The configuration is checked at init().
TEST(ArmSearch, RejectsBadConfig)
{
	BlobFitter f;
	FitConfig fc;
	fc.armSearch.abductions = kMaxArmTurns + 1;
	EXPECT_FALSE(f.init(100, fc).isOk());
	fc = FitConfig{};
	fc.armSearch.inflation = 0.f;
	EXPECT_FALSE(f.init(100, fc).isOk());
}
