// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include "pirouette/mocap/mocap.h"

#include "test_util.h"

using namespace pirouette;
using namespace pirouette::mocap;

TEST(Retarget, CmuAmcResidual)
{
	const Clip c = loadClip(dataPath("05_02_200.amc"), dataPath("05.asf"));
	const Retargeted r = retarget(c);
	ASSERT_EQ(r.poses.size(), size_t(c.frames));
	EXPECT_EQ(r.fps, 120.0);
	// docs/mocap.md: legs exact, upper body limited by the rigid neck and the
	// single spine joint; the whole 05_02 clip gives ~14 mm.
	EXPECT_LT(r.residualMeanMm, 20.0);
	EXPECT_LT(r.residualMaxMm, 120.0);
	for (int j :
	     { body::JPelvis, body::JLHip, body::JRHip, body::JLKnee, body::JRKnee, body::JLAnkle, body::JRAnkle })
		EXPECT_LT(r.jointMaxMm[j], 0.01) << body::kEvalJointNames[j];
	// Plausible subject: shin 35-50 cm, forearm+wrist 20-35 cm.
	EXPECT_GT(r.model.offset[body::LFoot].norm(), 350);
	EXPECT_LT(r.model.offset[body::LFoot].norm(), 500);
	EXPECT_GT(r.model.offset[body::LHand].norm(), 200);
	EXPECT_LT(r.model.offset[body::LHand].norm(), 350);
	// θ within (-π, π] on average, knees flexed positive.
	double knee = 0;
	for (const auto &p : r.poses)
		knee += p.theta[size_t(body::dofIndex("l_knee"))];
	EXPECT_GT(knee / double(r.poses.size()), 0.0);
}

TEST(Retarget, BvhVariants)
{
	for (const char *f : { "05_02_201.bvh", "01_01_30.bvh", "131_01_max_60.bvh", "16_15_mb_120.bvh" }) {
		const Retargeted r = retarget(loadBvh(dataPath(f)));
		EXPECT_LT(r.residualMeanMm, 20.0) << f;
		EXPECT_LT(r.jointMaxMm[body::JLAnkle], 0.5) << f;
	}
}

TEST(Retarget, MissingJointIsAClearError)
{
	const std::string legsOnly = "HIERARCHY\nROOT root\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
				     "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n";
	try {
		retarget(parseBvh(legsOnly, "x.bvh"));
		ADD_FAILURE();
	} catch (const std::runtime_error &e) {
		EXPECT_NE(std::string(e.what()).find("no joint for the evaluation joint 'thorax'"), std::string::npos)
			<< e.what();
	}
}

TEST(Resample, RatesAndSlerp)
{
	const Clip c = loadClip(dataPath("05_02_200.amc"), dataPath("05.asf"));
	const Retargeted r = retarget(c);
	// 200 frames at 120 fps span 199/120 s: 30 fps gives frames 0..49 (t = 49/30 <= 199/120).
	const auto p30 = resample(r.poses, 120, 30);
	EXPECT_EQ(p30.size(), 50u);
	for (size_t k = 0; k < p30.size(); ++k) {
		EXPECT_EQ(p30[k].theta, r.poses[4 * k].theta) << "120 -> 30 picks every 4th frame";
		EXPECT_EQ(p30[k].rootPos, r.poses[4 * k].rootPos);
	}
	const auto p300 = resample(r.poses, 120, 300);
	EXPECT_EQ(p300.size(), 498u); // floor(199 / 120 * 300) + 1
	// Super-sampled frame 5 (t = 1/60 s) is input frame 2 exactly; frame 1 lies 0.4 of the way 0 -> 1.
	EXPECT_EQ(p300[5].theta, r.poses[2].theta);
	const double t = 0.4;
	EXPECT_NEAR(p300[1].theta[3], r.poses[0].theta[3] + t * (r.poses[1].theta[3] - r.poses[0].theta[3]), 1e-12);
	EXPECT_LT(p300[1].root.angularDistance(r.poses[0].root.slerp(t, r.poses[1].root)), 1e-9);
	EXPECT_NEAR(p300[1].root.norm(), 1.0, 1e-12);
	// Identity rate changes nothing.
	const auto same = resample(r.poses, 120, 120);
	ASSERT_EQ(same.size(), r.poses.size());
	EXPECT_EQ(same.back().theta, r.poses.back().theta);
}

TEST(Features, SequenceRoundTrip)
{
	const Clip c = loadClip(dataPath("05_02_200.amc"), dataPath("05.asf"));
	const Retargeted r = retarget(c);
	const auto p30 = resample(r.poses, 120, 30);
	const auto y = sequenceFeatures(p30, 30);
	ASSERT_EQ(y.size(), p30.size());
	body::Pose<double> cur = p30[0];
	double worst = 0;
	for (size_t i = 1; i < y.size(); ++i) {
		body::Pose<double> next;
		body::poseFromFeatures<double>(cur, y[i], 30.0, next);
		cur = next;
		worst = std::max(worst, cur.root.angularDistance(p30[i].root));
		for (int d = 0; d < body::kNumDof; ++d)
			EXPECT_EQ(cur.theta[size_t(d)], p30[i].theta[size_t(d)]);
	}
	EXPECT_LT(worst, 1e-12);
	for (int k = body::kFeatThetaDot; k < body::kNumFeatures; ++k)
		EXPECT_EQ(y[0][size_t(k)], 0.0) << "frame 0 has zero velocity";
}
