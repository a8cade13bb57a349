// SPDX-License-Identifier: Apache-2.0
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <new>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/body/body.h"

// Counting allocation hook: the float FK must not allocate.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> gAllocs{ 0 };
void *operator new(std::size_t n)
{
	++gAllocs;
	if (void *p = std::malloc(n ? n : 1))
		return p;
	throw std::bad_alloc();
}
void operator delete(void *p) noexcept { std::free(p); }
void operator delete(void *p, std::size_t) noexcept { std::free(p); }

using namespace pirouette::body;

TEST(Tables, Consistent)
{
	int dofs = 0;
	for (int s = 0; s < kNumSegments; ++s) {
		EXPECT_LT(kSegments[s].parent, s) << "parents before children";
		if (kSegments[s].dofCount > 0) {
			EXPECT_EQ(kSegments[s].firstDof, dofs);
			for (int k = 0; k < kSegments[s].dofCount; ++k)
				EXPECT_EQ(kDofs[dofs + k].segment, s);
		}
		dofs += kSegments[s].dofCount;
	}
	EXPECT_EQ(dofs, kNumDof);
	for (int d = 0; d < kNumDof; ++d) {
		EXPECT_LT(kDofs[d].minRad, kDofs[d].maxRad);
		EXPECT_EQ(dofIndex(kDofs[d].name), d);
	}
	for (int s = 0; s + 1 < kNumSegments; ++s)
		if (kSegments[s].dofCount == 3) {
			// Three orthogonal axes per 3-DOF joint.
			const int d = kSegments[s].firstDof;
			EXPECT_EQ((1 << kDofs[d].axis) | (1 << kDofs[d + 1].axis) | (1 << kDofs[d + 2].axis), 7);
		}
	EXPECT_EQ(evalJointIndex("l_knee"), JLKnee);
	EXPECT_EQ(evalJointIndex("nope"), -1);
	EXPECT_EQ(segmentIndex("r_foot"), RFoot);
}

TEST(Fk, RestPoseIsTPose)
{
	const BodyModel m = defaultBodyModel();
	Pose<double> p;
	p.rootPos = Vec3<double>(100, 1000, -50);
	FkResult<double> fk;
	forwardKinematics(m, p, fk);
	const auto &j = fk.joints;
	EXPECT_LT((j[JPelvis] - p.rootPos).norm(), 1e-12);
	// Left side at +X, legs down, arms sideways, head up.
	EXPECT_GT(j[JLHip].x(), j[JRHip].x());
	EXPECT_NEAR(j[JLKnee].x(), j[JLHip].x(), 1e-9);
	EXPECT_LT(j[JLAnkle].y(), j[JLKnee].y());
	EXPECT_NEAR(j[JLWrist].y(), j[JLShoulder].y(), 1e-9);
	EXPECT_GT(j[JLWrist].x(), j[JLElbow].x());
	EXPECT_LT(j[JRWrist].x(), j[JRElbow].x());
	EXPECT_GT(j[JHead].y(), j[JThorax].y());
	for (int s = 0; s < kNumSegments; ++s)
		EXPECT_LT((fk.bones[s].rotation - Mat3<double>::Identity()).norm(), 1e-15);
}

TEST(Fk, JointSignConventions)
{
	const BodyModel m = defaultBodyModel();
	FkResult<double> rest, fk;
	Pose<double> p;
	forwardKinematics(m, p, rest);
	// Knee flexion moves the ankle backwards (-Z); hip_x < 0 swings the leg forward.
	p.theta[dofIndex("l_knee")] = 0.5;
	forwardKinematics(m, p, fk);
	EXPECT_LT(fk.joints[JLAnkle].z(), rest.joints[JLAnkle].z() - 50);
	p = {};
	p.theta[dofIndex("l_hip_x")] = -0.5;
	forwardKinematics(m, p, fk);
	EXPECT_GT(fk.joints[JLKnee].z(), rest.joints[JLKnee].z() + 50);
	// Elbow flexion brings the forearm forward (+Z) in the T-pose, both sides.
	p = {};
	p.theta[dofIndex("l_elbow")] = 0.5;
	p.theta[dofIndex("r_elbow")] = 0.5;
	forwardKinematics(m, p, fk);
	EXPECT_GT(fk.joints[JLWrist].z(), rest.joints[JLWrist].z() + 50);
	EXPECT_GT(fk.joints[JRWrist].z(), rest.joints[JRWrist].z() + 50);
	// spine_x > 0 bends forward.
	p = {};
	p.theta[dofIndex("spine_x")] = 0.5;
	forwardKinematics(m, p, fk);
	EXPECT_GT(fk.joints[JHead].z(), rest.joints[JHead].z() + 50);
	// Bone lengths are preserved whatever the pose.
	std::mt19937 rng(3);
	std::uniform_real_distribution<double> u(-3, 3);
	for (auto &t : p.theta)
		t = u(rng);
	p.root = Quat<double>(Eigen::AngleAxisd(1.0, Vec3<double>(1, 2, 3).normalized()));
	forwardKinematics(m, p, fk);
	EXPECT_NEAR((fk.joints[JLKnee] - fk.joints[JLAnkle]).norm(), m.offset[LFoot].norm(), 1e-9);
	EXPECT_NEAR((fk.joints[JRElbow] - fk.joints[JRWrist]).norm(), m.offset[RHand].norm(), 1e-9);
	for (int s = 0; s < kNumSegments; ++s)
		EXPECT_LT((fk.bones[s].rotation.transpose() * fk.bones[s].rotation - Mat3<double>::Identity()).norm(),
			  1e-12);
}

TEST(Fk, FloatMatchesDoubleAndDoesNotAllocate)
{
	const BodyModel m = defaultBodyModel();
	const BodyModelF mf = m.cast<float>();
	std::mt19937 rng(7);
	std::uniform_real_distribution<double> u(-1.5, 1.5);
	std::vector<Pose<double>> poses(256);
	for (auto &p : poses) {
		for (auto &t : p.theta)
			t = u(rng);
		p.root = Quat<double>(Eigen::AngleAxisd(u(rng), Vec3<double>(u(rng), u(rng), 1).normalized()));
		p.rootPos = Vec3<double>(u(rng) * 1000, 900 + u(rng) * 100, u(rng) * 1000);
	}
	std::vector<Pose<float>> posesF;
	for (const auto &p : poses)
		posesF.push_back(p.cast<float>());
	FkResult<double> fd;
	FkResult<float> ff;
	double worst = 0;
	const long before = gAllocs.load();
	for (int rep = 0; rep < 20; ++rep)
		for (size_t i = 0; i < poses.size(); ++i) {
			forwardKinematics(mf, posesF[i], ff);
			boneFrames(mf, posesF[i], ff.bones);
		}
	EXPECT_EQ(gAllocs.load(), before) << "float FK allocated";
	for (size_t i = 0; i < poses.size(); ++i) {
		forwardKinematics(m, poses[i], fd);
		forwardKinematics(mf, posesF[i], ff);
		for (int j = 0; j < kNumEvalJoints; ++j)
			worst = std::max(worst, (fd.joints[j] - ff.joints[j].cast<double>()).norm());
	}
	EXPECT_LT(worst, 0.01) << "float FK within 0.01 mm of double";
}

TEST(BodyModel, FlatRoundTripAndClamp)
{
	const BodyModel m = defaultBodyModel();
	std::array<double, BodyModel::kFlatSize> flat;
	m.toFlat(flat);
	BodyModel back;
	back.fromFlat(flat);
	for (int s = 0; s < kNumSegments; ++s) {
		EXPECT_EQ(back.offset[s], m.offset[s]);
		EXPECT_EQ(back.tip[s], m.tip[s]);
		EXPECT_EQ(back.radius[s], m.radius[s]);
	}
	for (int j = 0; j < kNumEvalJoints; ++j)
		EXPECT_EQ(back.jointOffset[j], m.jointOffset[j]);
	Pose<double> p;
	p.theta.fill(10.0);
	clampToLimits(p);
	for (int d = 0; d < kNumDof; ++d) {
		const bool fullCircle = kDofs[d].maxRad - kDofs[d].minRad > 6.2f;
		EXPECT_FLOAT_EQ(float(p.theta[d]), fullCircle ? 10.f : kDofs[d].maxRad) << kDofs[d].name;
	}
}

// config/body/joints.yaml documents kDofs; keep them equal.
TEST(Tables, MatchConfigJointsYaml)
{
	std::ifstream in(std::string(PIROUETTE_SOURCE_DIR) + "/config/body/joints.yaml");
	ASSERT_TRUE(in) << "config/body/joints.yaml";
	std::string line;
	int d = 0;
	while (std::getline(in, line)) {
		if (line.find("{ index: ") == std::string::npos)
			continue;
		ASSERT_LT(d, kNumDof);
		const DofInfo &k = kDofs[d];
		auto has = [&](const std::string &s) {
			return line.find(s) != std::string::npos;
		};
		EXPECT_TRUE(has("index: " + std::to_string(d) + ",")) << line;
		EXPECT_TRUE(has(std::string("name: ") + k.name + ",")) << line;
		EXPECT_TRUE(has(std::string("segment: ") + kSegments[k.segment].name + ",")) << line;
		EXPECT_TRUE(has(std::string("axis: ") + "XYZ"[k.axis] + ",")) << line;
		EXPECT_TRUE(has("sign: " + std::to_string(k.sign) + ",")) << line;
		EXPECT_TRUE(has("min_deg: " + std::to_string(int(std::lround(k.minRad / kDeg))) + ",")) << line;
		EXPECT_TRUE(has("max_deg: " + std::to_string(int(std::lround(k.maxRad / kDeg))) + " }")) << line;
		++d;
	}
	EXPECT_EQ(d, kNumDof);
}
