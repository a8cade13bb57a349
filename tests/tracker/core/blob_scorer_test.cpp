// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/blob_scorer.h"

#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "pirouette/core/gp_mean.h"
#include "pirouette/core/model_adapter.h"
#include "pirouette/core/particle_filter.h"

#include "synthetic_model.h"

using namespace pirouette;
using namespace pirouette::core;

namespace {

struct Scene {
	body::BodyModelF body = body::defaultBodyModel().cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes{};
	evidence::AppearanceModel appearance;
	int blobs = 0;

	Scene()
	{
		blobs = defaultBlobShapes(body, shapes);
		EXPECT_TRUE(appearance.init({ shapes.data(), size_t(blobs) }, body::kNumSegments));
	}

	// The evidence a perfect fit would give for a pose.
	void evidenceFor(const Pose &p, evidence::BlobMixture &out) const
	{
		body::Pose<float> bp;
		poseFromEstimate(p, bp);
		std::array<body::BoneFrame<float>, body::kNumSegments> bones;
		body::boneFrames(body, bp, bones);
		std::array<evidence::BoneFrame, body::kNumSegments> eb;
		for (int i = 0; i < body::kNumSegments; ++i) {
			eb[i].rotation = bones[i].rotation;
			eb[i].origin = bones[i].origin;
		}
		appearance.generate(eb, out);
	}
};

} // namespace

TEST(BlobScorer, DefaultShapesCoverTheBody)
{
	Scene s;
	EXPECT_GE(s.blobs, 12);
	EXPECT_LE(s.blobs, body::kNumSegments);
}

TEST(BlobScorer, TruePoseScoresZeroAndPerturbationsMore)
{
	Scene s;
	BlobKlScorer scorer;
	ASSERT_TRUE(scorer.init(s.body, s.appearance));
	Pose truth;
	truth.rootPos[1] = 1000.f;
	truth.jointAngles[3] = 0.5f;  // left shoulder
	truth.jointAngles[14] = 0.8f; // left knee
	evidence::BlobMixture g;
	s.evidenceFor(truth, g);
	scorer.setEvidence(g);
	EXPECT_NEAR(scorer.scorePose(truth), 0.f, 1e-3f);
	float last = 0.f;
	for (float delta : { 0.1f, 0.3f, 0.6f }) {
		Pose p = truth;
		p.jointAngles[14] += delta;
		const float d = scorer.scorePose(p);
		EXPECT_GT(d, last) << delta;
		last = d;
	}
	Pose moved = truth;
	moved.rootPos[0] += 100.f;
	EXPECT_GT(scorer.scorePose(moved), 0.5f);
}

TEST(BlobScorer, FilterTracksSyntheticMotionThroughBlobs)
{
	// The synthetic latent model's poses, rendered as blob evidence; the
	// particle filter with the KL likelihood follows them.
	Scene s;
	coretest::SyntheticModel sm;
	FilterConfig c;
	c.particles = 150;
	c.weightPower = 2.f;
	c.rootPosSigmaMm = 5.f;
	LatentParticleFilter pf;
	ASSERT_TRUE(pf.init(sm.model, c));
	RootHint hint;
	hint.rootPos[1] = 1000.f;
	hint.posSigmaMm = 20.f;
	hint.yawSigmaRad = 0.f;
	pf.reinitialise(hint);
	BlobKlScorer scorer;
	ASSERT_TRUE(scorer.init(s.body, s.appearance));
	GpMean truthGp;
	int outputs[22];
	for (int j = 0; j < 19; ++j)
		outputs[j] = j;
	for (int j = 0; j < 3; ++j)
		outputs[19 + j] = 38 + j;
	ASSERT_TRUE(truthGp.init(sm.model.gp, outputs, 22));
	evidence::BlobMixture g;
	float rootQuat[4] = { 1.f, 0.f, 0.f, 0.f };
	double sum = 0;
	int n = 0;
	for (int t = 0; t < 80; ++t) {
		Pose truth;
		truth.rootPos[1] = 1000.f;
		float x[8], y[22];
		sm.truthLatent(t, 0.3f, x);
		truthGp.evaluate(x, y);
		for (int j = 0; j < 19; ++j)
			truth.jointAngles[j] = y[j];
		// The root turns by the GP's exp(q_dot), as the particles do (§5.4).
		float dq[4];
		detail::expMapToQuat(y + 19, dq);
		detail::quatMul(rootQuat, dq, truth.rootQuat);
		detail::quatNormalise(truth.rootQuat);
		for (int k = 0; k < 4; ++k)
			rootQuat[k] = truth.rootQuat[k];
		s.evidenceFor(truth, g);
		scorer.setEvidence(g);
		ASSERT_TRUE(pf.predict());
		ASSERT_TRUE(pf.update(scorer));
		if (t >= 10) {
			// 3-D error of the evaluation joints: twist about a bone is
			// invisible to ellipsoidal blobs, so joint angles are the wrong yardstick.
			body::Pose<float> a, b;
			poseFromEstimate(pf.estimate().pose, a);
			poseFromEstimate(truth, b);
			body::FkResult<float> fa, fb;
			body::forwardKinematics(s.body, a, fa);
			body::forwardKinematics(s.body, b, fb);
			for (int j = 0; j < body::kNumEvalJoints; ++j) {
				sum += (fa.joints[j] - fb.joints[j]).norm();
				n++;
			}
		}
	}
	EXPECT_LT(sum / n, 60.0) << "mean 3-D joint error (mm)";
}
