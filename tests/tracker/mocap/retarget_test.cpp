// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <cmath>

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
	for (const body::Segment s : { body::Torso, body::LUpperArm, body::RUpperArm, body::LThigh, body::RThigh }) {
		const Eigen::Quaterniond qa(jointRotation(s, r.poses[0].theta)), qb(jointRotation(s, r.poses[1].theta));
		EXPECT_LT(Eigen::Quaterniond(jointRotation(s, p300[1].theta)).angularDistance(qa.slerp(t, qb)), 1e-9)
			<< "joints are interpolated as rotations: " << body::kSegments[s].name;
	}
	const int knee = body::dofIndex("l_knee");
	EXPECT_NEAR(p300[1].theta[size_t(knee)],
		    r.poses[0].theta[size_t(knee)] +
			    t * (r.poses[1].theta[size_t(knee)] - r.poses[0].theta[size_t(knee)]),
		    1e-12);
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

namespace {

double dofLo(int d) { return body::kDofs[size_t(d)].minRad; }
double dofHi(int d) { return body::kDofs[size_t(d)].maxRad; }

// Decomposes a sequence of true angle triples of `seg` the way retarget() does
// (each frame from the previous result) and checks: the rotation is
// reproduced, θ stays in the limits, and the step per frame stays below
// `maxStep`. Returns the decomposed sequence.
std::vector<std::array<double, body::kNumDof>>
decomposeSequence(body::Segment seg, const std::vector<std::array<double, 3>> &truth, double maxStep)
{
	const int d0 = body::kSegments[seg].firstDof;
	std::vector<std::array<double, body::kNumDof>> out;
	std::array<double, body::kNumDof> prev{}, cur{}, th{};
	for (size_t f = 0; f < truth.size(); ++f) {
		for (int c = 0; c < 3; ++c)
			th[size_t(d0 + c)] = truth[f][size_t(c)];
		const Eigen::Matrix3d r = jointRotation(seg, th);
		jointAngles(seg, r, prev, cur);
		EXPECT_LT((jointRotation(seg, cur) - r).norm(), 1e-9) << "frame " << f;
		for (int c = 0; c < 3; ++c) {
			const int d = d0 + c;
			EXPECT_GE(cur[size_t(d)], dofLo(d) - 1e-12) << body::kDofs[size_t(d)].name << " frame " << f;
			EXPECT_LE(cur[size_t(d)], dofHi(d) + 1e-12) << body::kDofs[size_t(d)].name << " frame " << f;
			if (f > 0) {
				EXPECT_LT(std::fabs(cur[size_t(d)] - prev[size_t(d)]), maxStep)
					<< body::kDofs[size_t(d)].name << " frame " << f;
			}
		}
		out.push_back(cur);
		prev = cur;
	}
	return out;
}

} // namespace

TEST(Retarget, HipThroughGimbalLockIsContinuous)
{
	// Right leg raised sideways past horizontal (r_hip_z = -90° is the lock of
	// its X-Z-Y chain, the limits reach -120°), flexing and twisting on the
	// way; frame 50 is exactly at the lock. The limits pick the branch, so θ
	// follows the true angles.
	const double deg = M_PI / 180;
	std::vector<std::array<double, 3>> truth;
	for (int f = 0; f <= 100; ++f) {
		const double u = f / 100.0;
		truth.push_back(
			{ (-20 + 15 * std::sin(2 * M_PI * u)) * deg, (-70 - 40 * u) * deg, (10 + 30 * u) * deg });
	}
	const auto got = decomposeSequence(body::RThigh, truth, 3 * deg);
	const int d0 = body::kSegments[body::RThigh].firstDof;
	for (size_t f = 0; f < truth.size(); ++f)
		if (f != 50) {
			for (int c = 0; c < 3; ++c)
				EXPECT_NEAR(got[f][size_t(d0 + c)], truth[f][size_t(c)], 1e-6) << "frame " << f;
		}
}

TEST(Retarget, ShoulderAtGimbalLockSplitsTheStep)
{
	// Left arm raised forward to horizontal (l_shoulder_y = -90°, the lock of
	// its Z-Y-X chain) and lowered, twisting all the while: at the lock only
	// θ_z + θ_x is defined and its change is split between the two.
	const double deg = M_PI / 180;
	std::vector<std::array<double, 3>> truth;
	for (int f = 0; f <= 40; ++f)
		truth.push_back({ -30 * deg, (-90 + 2.0 * std::abs(f - 20)) * deg, (-20 + f) * deg });
	const auto got = decomposeSequence(body::LUpperArm, truth, 3 * deg);
	const int d0 = body::kSegments[body::LUpperArm].firstDof;
	// The two lock-adjacent frames are exact; at the lock the z and x steps are
	// equal halves of the change of θ_z + θ_x (the minimum-norm split).
	for (const size_t f : { size_t(19), size_t(21) })
		for (int c = 0; c < 3; ++c)
			EXPECT_NEAR(got[f][size_t(d0 + c)], truth[f][size_t(c)], 1e-6) << "frame " << f;
	const double dz = got[20][size_t(d0)] - got[19][size_t(d0)],
		     dx = got[20][size_t(d0 + 2)] - got[19][size_t(d0 + 2)];
	EXPECT_NEAR(dz, dx, 1e-9);
	EXPECT_NEAR(dz + dx, 1 * deg, 1e-9);
}

TEST(Retarget, TwistDoesNotWind)
{
	// Right arm circling three times around its gimbal-lock direction
	// (straight forward) at 5°: the old unwrapping let θ_z and θ_x wind by whole
	// turns; now every θ stays inside ±180° and reproduces the rotation.
	const double deg = M_PI / 180;
	std::array<double, body::kNumDof> prev{}, cur{};
	const int d0 = body::kSegments[body::RUpperArm].firstDof;
	double lo = 1e9, hi = -1e9;
	for (int f = 0; f <= 360; ++f) {
		const double phi = 3 * 2 * M_PI * f / 360.0;
		// Bone direction 5° off +Z (forward), no twist of its own.
		const Eigen::Vector3d dir(std::sin(5 * deg) * std::cos(phi), std::sin(5 * deg) * std::sin(phi),
					  std::cos(5 * deg));
		const Eigen::Matrix3d r =
			Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(-1, 0, 0), dir).toRotationMatrix();
		jointAngles(body::RUpperArm, r, prev, cur);
		EXPECT_LT((jointRotation(body::RUpperArm, cur) - r).norm(), 1e-9);
		for (int c = 0; c < 3; ++c) {
			lo = std::min(lo, cur[size_t(d0 + c)]);
			hi = std::max(hi, cur[size_t(d0 + c)]);
		}
		prev = cur;
	}
	EXPECT_GE(lo, -M_PI - 1e-6);
	EXPECT_LE(hi, M_PI + 1e-6);
}

TEST(Retarget, DanceClipAnglesStayBounded)
{
	// The 1 s of 05_05 and 05_10 where the old decomposition (nearest the
	// previous frame, unwrapped) wound most: in the whole-clip sequences θ
	// spanned 633° (05_05 r_hip_y) and 553° over these frames
	// (docs/body-model.md). A window keeps the test quick under ASan.
	const std::string dir = std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/clips/";
	for (const auto &[clip, first] : { std::pair{ "05_05.amc", 300 }, std::pair{ "05_10.amc", 140 } }) {
		Clip src = loadClip(dir + clip, dir + "05.asf");
		const int n = 120, nj = src.jointCount();
		ASSERT_GE(src.frames, first + n) << clip;
		src.rootPos = std::vector(src.rootPos.begin() + first, src.rootPos.begin() + first + n);
		src.rotation = std::vector(src.rotation.begin() + ptrdiff_t(first) * nj,
					   src.rotation.begin() + ptrdiff_t(first + n) * nj);
		src.frames = n;
		const Retargeted r = retarget(src);
		const ThetaStats st = thetaStats(r.poses);
		for (int d = 0; d < body::kNumDof; ++d)
			EXPECT_LE(st.max[size_t(d)] - st.min[size_t(d)], 2 * M_PI + 1e-6)
				<< clip << " " << body::kDofs[size_t(d)].name;
		// Away from gimbal lock (|cos θ_b| > 1/2) θ follows the rotation
		// continuously: each step (the short way round, as θ̇ takes it) is at
		// most a few times the joint's rotation angle in that frame. Near the
		// lock the outer angles may swing faster; that is the chart, not a flip.
		double worst = 0;
		int checked = 0;
		for (const body::Segment seg :
		     { body::Torso, body::LUpperArm, body::RUpperArm, body::LThigh, body::RThigh }) {
			const int d0 = body::kSegments[seg].firstDof;
			for (size_t i = 1; i < r.poses.size(); ++i) {
				const auto &p0 = r.poses[i - 1].theta, &p1 = r.poses[i].theta;
				if (std::cos(p0[size_t(d0 + 1)]) < 0.5 || std::cos(p1[size_t(d0 + 1)]) < 0.5)
					continue;
				const double rot = Eigen::Quaterniond(jointRotation(seg, p0))
							   .angularDistance(Eigen::Quaterniond(jointRotation(seg, p1)));
				for (int c = 0; c < 3; ++c)
					worst = std::max(worst, std::fabs(body::wrapAngle(p1[size_t(d0 + c)] -
											  p0[size_t(d0 + c)])) /
									std::max(rot, 1e-3));
				++checked;
			}
		}
		EXPECT_GT(checked, 400) << clip;
		EXPECT_LT(worst, 4.0) << clip << ": a step away from gimbal lock larger than the rotation allows";
		EXPECT_LT(r.residualMeanMm, 15.0) << clip;
	}
}
