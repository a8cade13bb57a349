// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/keypoint_scorer.h"

#include <cmath>

#include <gtest/gtest.h>

#include "pirouette/core/blob_scorer.h"

using namespace pirouette;
using namespace pirouette::core;

TEST(KeypointScorer, TruePoseScoresZeroAndRootOverrideHelps)
{
	const body::BodyModelF body = body::defaultBodyModel().cast<float>();
	common::CameraCalibration cal;
	cal.imageWidth = 320;
	cal.imageHeight = 240;
	cal.cameraMatrix << 290, 0, 159.5, 0, 290, 119.5, 0, 0, 1;
	cal.R << 1, 0, 0, 0, -1, 0, 0, 0, -1; // looking down -Z world, Y up -> image y down
	cal.T << 0, 1000, 4000;
	KeypointScorer s;
	s.init(body, cal.projector(), 4.f);
	Pose truth;
	truth.rootPos[1] = 950.f;
	truth.jointAngles[14] = 0.7f;
	body::Pose<float> bp;
	poseFromEstimate(truth, bp);
	body::FkResult<float> fk;
	body::forwardKinematics(body, bp, fk);
	std::array<std::array<float, 2>, body::kNumEvalJoints> px{};
	std::array<bool, body::kNumEvalJoints> vis{};
	const common::Projector pr = cal.projector();
	for (int j = 0; j < body::kNumEvalJoints; ++j) {
		ASSERT_TRUE(pr.project(fk.joints[size_t(j)].x(), fk.joints[size_t(j)].y(), fk.joints[size_t(j)].z(),
				       px[size_t(j)][0], px[size_t(j)][1]));
		vis[size_t(j)] = true;
	}
	s.setObservation(px, vis);
	Pose bent = truth;
	bent.jointAngles[14] = 0.f;
	Pose shifted = truth;
	shifted.rootPos[0] += 200.f;
	Pose batch[3] = { truth, bent, shifted };
	float angles[3 * 19], quats[12], pos[9];
	for (int i = 0; i < 3; ++i) {
		for (int j = 0; j < 19; ++j)
			angles[i * 19 + j] = batch[i].jointAngles[j];
		for (int c = 0; c < 4; ++c)
			quats[i * 4 + c] = batch[i].rootQuat[c];
		for (int c = 0; c < 3; ++c)
			pos[i * 3 + c] = batch[i].rootPos[c];
	}
	PoseBatch b{ 3, 19, angles, quats, pos };
	float d[3];
	ASSERT_TRUE(s.score(b, d));
	EXPECT_NEAR(d[0], 0.f, 1e-2f);
	EXPECT_GT(d[1], 1.f);
	EXPECT_GT(d[2], 10.f);
	s.setRootOverride(truth.rootPos); // the paper's ground-truth root
	ASSERT_TRUE(s.score(b, d));
	EXPECT_NEAR(d[2], 0.f, 1e-2f);
}
