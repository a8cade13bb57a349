// SPDX-License-Identifier: Apache-2.0
// The simulated subject from a mocap clip (firmware/sim_motion.h): segments
// that start anywhere in a take, placement in the capture volume, and the
// feet as the mocap has them (standing ankles at the mocap's height, shoes
// on the floor, not through it).
#include "sim_motion.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/sim/figure.h"

using namespace pirouette;

namespace {

const std::string kClips = std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/clips/";

firmware::SimMotion load(const std::string &subject, const std::string &take, firmware::MotionOptions o)
{
	firmware::SimMotion m;
	loadMotion({ kClips + subject + ".asf", kClips + take + ".amc" }, o, m);
	return m;
}

std::array<Eigen::Vector3d, body::kNumEvalJoints> joints(const firmware::SimMotion &m, uint64_t frame)
{
	std::array<Eigen::Vector3d, body::kNumEvalJoints> j;
	(void)m.skeleton(m.background + frame, &j);
	return j;
}

double hipYaw(const std::array<Eigen::Vector3d, body::kNumEvalJoints> &j)
{
	const Eigen::Vector3d d = j[body::JLHip] - j[body::JRHip];
	return std::atan2(d.z(), d.x());
}

} // namespace

TEST(SimMotion, SegmentStartsAnywhereInTheTake)
{
	firmware::MotionOptions whole;
	const firmware::SimMotion all = load("13", "13_30_jj", whole);
	firmware::MotionOptions seg;
	seg.start = 30;
	seg.frames = 30;
	const firmware::SimMotion part = load("13", "13_30_jj", seg);
	ASSERT_EQ(part.frames, 30u);
	ASSERT_GE(all.frames, 60u);
	// Same joints as the whole take's frames 30..59: centring and grounding
	// are of the whole take, so the segment keeps its place and height.
	for (uint64_t f = 0; f < 30; ++f) {
		const auto a = joints(all, 30 + f), b = joints(part, f);
		for (int k = 0; k < body::kNumEvalJoints; ++k)
			EXPECT_LT((a[size_t(k)] - b[size_t(k)]).norm(), 1e-6) << "frame " << f << " joint " << k;
	}
	// The segment's first frame is not the take's first frame.
	EXPECT_GT((joints(all, 0)[body::JLWrist] - joints(part, 0)[body::JLWrist]).norm(), 10.0);
	firmware::MotionOptions past;
	past.start = all.frames;
	EXPECT_THROW(load("13", "13_30_jj", past), std::runtime_error);
}

TEST(SimMotion, PlacementMovesAndTurnsTheSegmentRigidly)
{
	firmware::MotionOptions seg;
	seg.start = 20;
	seg.frames = 25;
	const firmware::SimMotion a = load("13", "13_30_jj", seg);
	firmware::MotionOptions placed = seg;
	placed.place = true;
	placed.placeXMm = 400;
	placed.placeZMm = -250;
	placed.placeYawRad = 2.0;
	const firmware::SimMotion b = load("13", "13_30_jj", placed);
	Eigen::Vector3d mean = Eigen::Vector3d::Zero();
	for (const auto &p : b.poses)
		mean += p.rootPos;
	mean /= double(b.poses.size());
	EXPECT_NEAR(mean.x(), 400.0, 1e-6);
	EXPECT_NEAR(mean.z(), -250.0, 1e-6);
	for (uint64_t f = 0; f < 25; f += 6) {
		const auto ja = joints(a, f), jb = joints(b, f);
		// Rigid: heights and distances kept; the heading turned by the yaw
		// (a rotation by +a about Y turns the XZ direction angle by -a).
		for (int k = 0; k < body::kNumEvalJoints; ++k) {
			EXPECT_NEAR(ja[size_t(k)].y(), jb[size_t(k)].y(), 1e-6);
			EXPECT_NEAR((ja[size_t(k)] - ja[body::JPelvis]).norm(),
				    (jb[size_t(k)] - jb[body::JPelvis]).norm(), 1e-6);
		}
		const double turn = std::remainder(hipYaw(ja) - hipYaw(jb), 2 * M_PI);
		EXPECT_NEAR(turn, 2.0, 1e-6) << "frame " << f;
	}
	// Seeded placement: inside the disc, different seeds differ, same seed same.
	firmware::MotionOptions s1, s2, s3;
	firmware::placementFromSeed(1, 600, s1);
	firmware::placementFromSeed(2, 600, s2);
	firmware::placementFromSeed(1, 600, s3);
	EXPECT_LE(std::hypot(s1.placeXMm, s1.placeZMm), 600.0);
	EXPECT_NE(s1.placeYawRad, s2.placeYawRad);
	EXPECT_EQ(s1.placeYawRad, s3.placeYawRad);
	EXPECT_EQ(s1.placeXMm, s3.placeXMm);
}

// Standing ankles at the mocap's height: the grounded clip's ankles are
// within 30 mm of the raw CMU clip's (whose floor is at Y = 0), on every
// frame; and the shoes touch the floor without going through it.
TEST(SimMotion, FeetAsTheMocapHasThem)
{
	for (const auto &[subject, take] : { std::pair<std::string, std::string>{ "13", "13_29_jj" },
					     std::pair<std::string, std::string>{ "14", "14_14_jj" } }) {
		firmware::MotionOptions raw;
		raw.ground = false;
		raw.center = false;
		const firmware::SimMotion r = load(subject, take, raw);
		firmware::MotionOptions grounded;
		grounded.center = false;
		const firmware::SimMotion g = load(subject, take, grounded);
		ASSERT_EQ(r.frames, g.frames);
		double minAnkle = 1e9, lowestShoe = 1e9;
		for (uint64_t f = 0; f < g.frames; ++f) {
			const auto jr = joints(r, f), jg = joints(g, f);
			for (int k : { body::JLAnkle, body::JRAnkle }) {
				EXPECT_NEAR(jg[size_t(k)].y(), jr[size_t(k)].y(), 30.0) << take << " frame " << f;
				minAnkle = std::min(minAnkle, jg[size_t(k)].y());
			}
			sim::Scene scene;
			sim::Skeleton sk = g.skeleton(g.background + f, nullptr);
			ASSERT_GT(sim::buildBody(sk, sim::BodyShape{}, scene), 0);
			for (int i = 0; i < scene.count; ++i) {
				const sim::Primitive &p = scene.prims[i];
				if (p.part != sim::kPartFootL && p.part != sim::kPartFootR)
					continue;
				lowestShoe = std::min(
					{ lowestShoe, double(p.a[1] - p.radii[0]), double(p.b[1] - p.radii[0]) });
			}
		}
		// The standing ankle is 80-110 mm up, as in the mocap (not 170-210).
		EXPECT_NEAR(minAnkle, firmware::kGroundAnkleMm, 1e-6) << take;
		EXPECT_GT(lowestShoe, -1.0) << take << ": a shoe goes through the floor";
		EXPECT_LT(lowestShoe, 5.0) << take << ": the shoes never touch the floor";
	}
}
