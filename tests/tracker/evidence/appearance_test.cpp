// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/appearance.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using namespace pirouette::evidence;

namespace {

BlobShape shape(int bone, float y, float sx, float sy, float sz)
{
	BlobShape s;
	s.bone = bone;
	s.mean[1] = y;
	s.cov[0] = sx * sx;
	s.cov[3] = sy * sy;
	s.cov[5] = sz * sz;
	s.colour[0] = 0.8f;
	s.weight = 1.f;
	return s;
}

} // namespace

TEST(Appearance, GenerateRotatesAndTranslates)
{
	const BlobShape shapes[] = { shape(0, 100.f, 50.f, 200.f, 30.f), shape(1, -50.f, 40.f, 40.f, 40.f) };
	AppearanceModel model;
	ASSERT_TRUE(model.init(shapes, 2).isOk());
	EXPECT_FLOAT_EQ(model.shapes()[0].weight, 0.5f);

	BoneFrame bones[2];
	bones[0].rotation = Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitZ()).toRotationMatrix();
	bones[0].origin = Eigen::Vector3f(10.f, 1000.f, -20.f);
	bones[1].origin = Eigen::Vector3f(0.f, 500.f, 0.f);

	BlobMixture mix;
	model.generate(bones, mix);
	ASSERT_EQ(mix.count, 2);
	// Rotating +90° about Z sends bone-Y to world -X.
	EXPECT_NEAR(mix.mean[0].x(), 10.f - 100.f, 1e-3f);
	EXPECT_NEAR(mix.mean[0].y(), 1000.f, 1e-3f);
	EXPECT_NEAR(mix.cov[0](0, 0), 200.f * 200.f, 1e-1f);
	EXPECT_NEAR(mix.cov[0](1, 1), 50.f * 50.f, 1e-1f);
	EXPECT_TRUE((mix.cov[0] * mix.covInv[0]).isIdentity(1e-4f));
	EXPECT_NEAR(mix.logDet[0], std::log(50.f * 50.f * 200.f * 200.f * 30.f * 30.f), 1e-3f);
	EXPECT_NEAR(mix.mean[1].y(), 450.f, 1e-3f);
	EXPECT_EQ(mix.bone[1], 1);

	BlobMixture copy = mix;
	copy.refresh(0);
	EXPECT_NEAR(copy.logDet[0], mix.logDet[0], 1e-3f);
}

TEST(Appearance, InitRejectsBadShapes)
{
	AppearanceModel model;
	BlobShape s = shape(0, 0.f, 10.f, 10.f, 10.f);
	EXPECT_FALSE(model.init({}, 1).isOk());
	BlobShape badBone = s;
	badBone.bone = 3;
	EXPECT_FALSE(model.init({ &badBone, 1 }, 2).isOk());
	BlobShape badCov = s;
	badCov.cov[5] = -1.f;
	EXPECT_FALSE(model.init({ &badCov, 1 }, 1).isOk());
	BlobShape many[kMaxBlobs + 1];
	for (BlobShape &m : many)
		m = s;
	EXPECT_FALSE(model.init(many, 1).isOk());
	EXPECT_FALSE(model.init({ &s, 1 }, kMaxBones + 1).isOk());
	EXPECT_TRUE(model.init({ &s, 1 }, 1).isOk());
}

TEST(Appearance, ColoursFollowSlowly)
{
	BlobShape s = shape(0, 0.f, 10.f, 10.f, 10.f);
	AppearanceModel model;
	ASSERT_TRUE(model.init({ &s, 1 }, 1).isOk());
	BlobMixture fitted;
	fitted.count = 1;
	fitted.weight[0] = 1.f;
	fitted.colour[0] = Eigen::Vector3f(0.f, 1.f, 0.f);
	model.updateColours(fitted, 0.25f);
	EXPECT_NEAR(model.shapes()[0].colour[0], 0.6f, 1e-6f);
	EXPECT_NEAR(model.shapes()[0].colour[1], 0.25f, 1e-6f);
}

TEST(Appearance, SetGeometryKeepsLearntColours)
{
	const BlobShape base[] = { shape(0, 0.f, 10.f, 10.f, 10.f), shape(1, 50.f, 20.f, 20.f, 20.f) };
	AppearanceModel model;
	ASSERT_TRUE(model.init(base, 2).isOk());
	BlobMixture fitted;
	fitted.count = 2;
	fitted.weight.fill(1.f);
	fitted.colour.fill(Eigen::Vector3f(0.f, 1.f, 0.f));
	fitted.colourVar.fill(0.01f);
	model.updateColours(fitted, 1.f);
	// The visitor's geometry: blob 1 longer and moved, weights 1 : 3.
	BlobShape visitor[] = { shape(0, 0.f, 10.f, 10.f, 10.f), shape(1, 60.f, 20.f, 30.f, 20.f) };
	visitor[1].weight = 3.f;
	ASSERT_TRUE(model.setGeometry(visitor).isOk());
	EXPECT_FLOAT_EQ(model.shapes()[1].mean[1], 60.f);
	EXPECT_FLOAT_EQ(model.shapes()[1].cov[3], 900.f);
	EXPECT_FLOAT_EQ(model.shapes()[1].weight, 0.75f);
	EXPECT_FLOAT_EQ(model.shapes()[1].colour[1], 1.f); // learnt, not the shape's 0
	EXPECT_FLOAT_EQ(model.shapes()[1].colourVar, 0.01f);
	// Wrong count or a bad covariance: refused, geometry unchanged.
	EXPECT_FALSE(model.setGeometry({ visitor, 1 }).isOk());
	visitor[0].cov[0] = -1.f;
	EXPECT_FALSE(model.setGeometry(visitor).isOk());
	EXPECT_FLOAT_EQ(model.shapes()[0].cov[0], 100.f);
}
