// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include "pirouette/mocap/mocap.h"

#include "test_util.h"

using namespace pirouette;
using namespace pirouette::mocap;

TEST(Reader, CgspeedBvh)
{
	const Clip c = loadBvh(dataPath("05_02_201.bvh"));
	EXPECT_EQ(c.format, "bvh");
	EXPECT_EQ(c.frames, 201);
	EXPECT_EQ(c.fps, 120.0);
	// 31 joints + 7 end sites, 96 channels.
	EXPECT_EQ(c.jointCount(), 38);
	int channels = 0;
	for (const auto &j : c.skeleton.joints)
		channels += int(j.channels.size());
	EXPECT_EQ(channels, 96);
	EXPECT_EQ(c.skeleton.joints[0].name, "Hips");
	EXPECT_NEAR(c.unitMm, 25.4 / 0.45, 1e-9) << "cgspeed unit guessed";
	EXPECT_EQ(c.skeleton.joints[0].channels[3], Channel::Zrotation);
	EXPECT_GE(c.skeleton.find("LeftHandIndex1"), 0);
}

TEST(Reader, OtherBvhVariants)
{
	const Clip old = loadBvh(dataPath("01_01_30.bvh")); // cgspeed 2008, LFingers
	EXPECT_EQ(old.frames, 30);
	EXPECT_GE(old.skeleton.find("LFingers"), 0);
	const Clip max = loadBvh(dataPath("131_01_max_60.bvh")); // 3ds Max names
	EXPECT_EQ(max.frames, 60);
	EXPECT_GE(max.skeleton.find("LeftKnee"), 0);
	const Clip mb = loadBvh(dataPath("16_15_mb_120.bvh")); // MotionBuilder, CMU names, ZXY, cm
	EXPECT_EQ(mb.frames, 120);
	EXPECT_EQ(mb.unitMm, 10.0);
	EXPECT_EQ(mb.skeleton.joints[0].channels[4], Channel::Xrotation);
	for (const Clip *c : { &old, &max, &mb }) {
		const auto map = mapEvalJoints(c->skeleton);
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			EXPECT_GE(map[j], 0) << c->path << " " << body::kEvalJointNames[j];
	}
}

TEST(Reader, AsfAmcCrlfAndLf)
{
	const Clip crlf = loadClip(dataPath("05_02_200.amc"), dataPath("05.asf"));
	EXPECT_EQ(crlf.format, "amc");
	EXPECT_EQ(crlf.frames, 200);
	EXPECT_EQ(crlf.fps, 120.0);
	EXPECT_NEAR(crlf.unitMm, 56.4444, 1e-4);
	EXPECT_EQ(crlf.skeleton.joints[0].name, "root");
	// 30 bones + root + end sites of the 7 leaves.
	EXPECT_EQ(crlf.jointCount(), 38);
	const Clip lf = loadAsfAmc(dataPath("131.asf"), dataPath("131_04_60.amc"));
	EXPECT_EQ(lf.frames, 60);
	const Clip imu = loadAsfAmc(dataPath("16.asf"), dataPath("16_15_120.amc"));
	EXPECT_EQ(imu.frames, 120);
	// Root translation is AMC units times the :units scale.
	EXPECT_GT(crlf.rootPos[0].y(), 500.0);
	EXPECT_LT(crlf.rootPos[0].y(), 1200.0);
	EXPECT_THROW(loadClip(dataPath("05_02_200.amc")), ParseError) << "AMC needs its ASF";
}

// Data README: BVH frame k+1 = AMC frame k; the lower body agrees as is, the
// upper body once the ASF thorax and wrist lengths are 0 (cgspeed drops them).
TEST(Reader, AmcAndBvhGiveTheSameJoints)
{
	const Clip bvh = loadBvh(dataPath("05_02_201.bvh"));
	std::string asf = readText(dataPath("05.asf"));
	const std::string amc = readText(dataPath("05_02_200.amc"));
	const Clip raw = parseAsfAmc(asf, "05.asf", amc, "05_02_200.amc");
	for (const char *b : { "thorax", "lwrist", "rwrist" })
		asf = zeroBoneLength(asf, b);
	const Clip fixed = parseAsfAmc(asf, "05.asf(thorax,wrists=0)", amc, "05_02_200.amc");
	ASSERT_EQ(bvh.frames, fixed.frames + 1);
	const auto mb = mapEvalJoints(bvh.skeleton), ma = mapEvalJoints(fixed.skeleton);
	std::vector<Eigen::Vector3d> pb, pa, pr;
	double worstAll = 0, worstLower = 0, upperRaw = 0;
	for (int k = 0; k < fixed.frames; ++k) {
		sourcePositions(bvh, k + 1, pb);
		sourcePositions(fixed, k, pa);
		sourcePositions(raw, k, pr);
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			const double e = (pb[size_t(mb[j])] - pa[size_t(ma[j])]).norm();
			worstAll = std::max(worstAll, e);
			const double er = (pb[size_t(mb[j])] - pr[size_t(ma[j])]).norm();
			if (j == body::JPelvis || j >= body::JLHip)
				worstLower = std::max(worstLower, er);
			if (j == body::JThorax)
				upperRaw = std::max(upperRaw, er);
		}
	}
	EXPECT_LT(worstAll, 0.05) << "mm, every eval joint, thorax/wrist lengths 0";
	EXPECT_LT(worstLower, 0.05) << "mm, pelvis and legs, unmodified ASF";
	EXPECT_GT(upperRaw, 80.0) << "the documented thorax offset quirk is visible";
}

TEST(Writer, RoundTripThroughOurReader)
{
	const Clip c = loadClip(dataPath("05_02_200.amc"), dataPath("05.asf"));
	const Retargeted r = retarget(c);
	const std::string text = bvhText(r.model, r.poses, r.fps);
	const Clip back = parseBvh(text, "written.bvh");
	EXPECT_EQ(back.frames, c.frames);
	EXPECT_EQ(back.fps, 120.0);
	EXPECT_EQ(back.unitMm, 1.0) << "written in mm";
	const auto map = mapEvalJoints(back.skeleton);
	std::vector<Eigen::Vector3d> pos;
	body::FkResult<double> fk;
	double worst = 0;
	for (int f = 0; f < back.frames; ++f) {
		sourcePositions(back, f, pos);
		body::forwardKinematics(r.model, r.poses[size_t(f)], fk);
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			worst = std::max(worst, (pos[size_t(map[j])] - fk.joints[j]).norm());
	}
	EXPECT_LT(worst, 0.01) << "mm: BVH joints = model FK joints";
	// Retargeting our own file is exact (it is the 19-DOF model).
	const Retargeted again = retarget(back);
	EXPECT_LT(again.residualMeanMm, 0.01);
	EXPECT_LT(again.residualMaxMm, 0.05);
	// writeBvh goes through a temporary file and leaves only the result.
	const std::string out = testing::TempDir() + "/mocap_writer_test.bvh";
	writeBvh(out, r.model, r.poses, r.fps);
	EXPECT_EQ(readText(out), text);
	EXPECT_TRUE(readText(out + ".tmp").empty());
}
