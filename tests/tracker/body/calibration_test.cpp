// SPDX-License-Identifier: Apache-2.0
// Visitor calibration (body/calibration.h) on real subjects: the body of CMU
// subject 13 (the jumping-jack model's training subject) calibrated to
// subject 14 from blob centres of subject 14's own jumping jacks.
#include "pirouette/body/calibration.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/mocap/mocap.h"

// Counting allocation hook: addFrame and solve run in the frame loop.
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

using namespace pirouette;
using namespace pirouette::body;

namespace {

const std::string kClips = PIROUETTE_TEST_DATA_DIR "/learn/clips/";

struct Subject {
	BodyModelF body;
	std::vector<Pose<float>> poses;
};

Subject load(const char *asf, const char *amc)
{
	// Every 4th frame (30 Hz): the same body and motion at a quarter of the
	// retargeting time (the test runs under ASan too).
	mocap::Clip c = mocap::loadAsfAmc(kClips + asf, kClips + amc);
	const size_t joints = c.skeleton.joints.size();
	int n = 0;
	for (int f = 0; f < c.frames; f += 4, ++n) {
		c.rootPos[size_t(n)] = c.rootPos[size_t(f)];
		for (size_t j = 0; j < joints; ++j)
			c.rotation[size_t(n) * joints + j] = c.rotation[size_t(f) * joints + j];
	}
	c.frames = n;
	c.fps /= 4.0;
	c.rootPos.resize(size_t(n));
	c.rotation.resize(size_t(n) * joints);
	const mocap::Retargeted r = mocap::retarget(c);
	Subject s;
	s.body = r.model.cast<float>();
	for (const Pose<double> &p : r.poses)
		s.poses.push_back(p.cast<float>());
	return s;
}

// One blob per segment at the middle of the bone (core::defaultBlobShapes).
std::vector<CalibrationAnchor> anchorsOf(const BodyModelF &b)
{
	std::vector<CalibrationAnchor> a;
	for (int s = 0; s < kNumSegments; ++s)
		if (b.tip[size_t(s)].norm() > 1.f)
			a.push_back({ s, 0.5f * b.tip[size_t(s)] });
	return a;
}

// Calibrates subject 13's body from subject 14's blob centres (each with
// Gaussian noise of `noiseMm` per axis), tracked poses = the true angles with
// `angleNoiseRad` added, root off by up to 100 mm. Returns the calibrated body.
BodyModelF calibrate(const Subject &visitor, const BodyModelF &base, float noiseMm, float angleNoiseRad, int frames,
		     float *rms = nullptr)
{
	const std::vector<CalibrationAnchor> baseAnchors = anchorsOf(base);
	const std::vector<CalibrationAnchor> trueAnchors = anchorsOf(visitor.body);
	BodyCalibrator cal;
	EXPECT_TRUE(cal.init(base, baseAnchors));
	std::mt19937 rng(7);
	std::normal_distribution<float> n(0.f, 1.f);
	const int step = std::max(1, int(visitor.poses.size()) / frames);
	std::vector<Eigen::Vector3f> observed(baseAnchors.size());
	std::vector<float> w(baseAnchors.size(), 1.f);
	// The pelvis and torso blobs sit where each subject's mocap splits the
	// spine (pelvis tip 50 mm on subject 13, 113 mm on 14), not where its
	// size puts them: left out, as VisitorCalibration does.
	for (size_t i = 0; i < w.size(); ++i)
		if (baseAnchors[i].segment == Pelvis || baseAnchors[i].segment == Torso)
			w[i] = 0.f;
	for (size_t f = 0; f < visitor.poses.size(); f += size_t(step)) {
		const Pose<float> &truth = visitor.poses[f];
		std::array<BoneFrame<float>, kNumSegments> bones;
		boneFrames(visitor.body, truth, bones);
		for (size_t i = 0; i < trueAnchors.size(); ++i)
			observed[i] = bones[size_t(trueAnchors[i].segment)].rotation * trueAnchors[i].mean +
				      bones[size_t(trueAnchors[i].segment)].origin +
				      noiseMm * Eigen::Vector3f(n(rng), n(rng), n(rng));
		Pose<float> tracked = truth;
		for (float &t : tracked.theta)
			t += angleNoiseRad * n(rng);
		tracked.rootPos += Eigen::Vector3f(50.f * n(rng), -80.f, 50.f * n(rng));
		cal.addFrame(tracked, observed, w);
	}
	Scales k{};
	EXPECT_TRUE(cal.solve(k));
	if (rms)
		*rms = cal.rmsResidual(k);
	return scaledBody(base, k);
}

// The groups the evaluation joints depend on.
constexpr int kChecked[] = { GTorso, GUpperArm, GForearm, GThigh, GShin };

} // namespace

TEST(Calibration, ScaledBodyStretchesSegments)
{
	const BodyModelF base = defaultBodyModel().cast<float>();
	Scales k;
	k.fill(1.f);
	k[GThigh] = 1.1f;
	k[GForearm] = 0.9f;
	const BodyModelF b = scaledBody(base, k);
	EXPECT_NEAR(groupLength(b, GThigh), 1.1f * groupLength(base, GThigh), 1e-3f);
	EXPECT_NEAR(groupLength(b, GForearm), 0.9f * groupLength(base, GForearm), 1e-3f);
	EXPECT_NEAR(groupLength(b, GShin), groupLength(base, GShin), 1e-3f);
	// Standing straight, the ankle drops by the thigh's extra length.
	FkResult<float> a, c;
	forwardKinematics(base, Pose<float>{}, a);
	forwardKinematics(b, Pose<float>{}, c);
	EXPECT_NEAR(c.joints[JLAnkle].y() - a.joints[JLAnkle].y(), -0.1f * groupLength(base, GThigh), 0.5f);
	EXPECT_NEAR((c.joints[JLWrist] - c.joints[JLElbow]).norm(), 0.9f * groupLength(base, GForearm), 0.5f);
}

TEST(Calibration, Subject13ToSubject14)
{
	const Subject s13 = load("13.asf", "13_29_jj.amc");
	const Subject s14 = load("14.asf", "14_14_jj.amc");
	for (int g = 0; g < kNumScaleGroups; ++g)
		printf("%-10s 13: %6.1f mm  14: %6.1f mm  ratio %.3f\n", kScaleGroupNames[size_t(g)],
		       double(groupLength(s13.body, g)), double(groupLength(s14.body, g)),
		       double(groupLength(s14.body, g) / groupLength(s13.body, g)));
	// Exact centres and angles: the factors are the length ratios up to the
	// bone directions, which differ between the subjects' mocap skeletons
	// (shoulders, neck): up to 4.2 % (torso).
	float rms = 0.f;
	const BodyModelF exact = calibrate(s14, s13.body, 0.f, 0.f, 60, &rms);
	// Noisy (blob centres 25 mm per axis, angles 3°), 60 frames.
	const BodyModelF noisy = calibrate(s14, s13.body, 25.f, 0.05f, 60);
	for (int g : kChecked) {
		const float want = groupLength(s14.body, g);
		printf("%-10s exact %6.1f  noisy %6.1f  want %6.1f mm\n", kScaleGroupNames[size_t(g)],
		       double(groupLength(exact, g)), double(groupLength(noisy, g)), double(want));
		EXPECT_NEAR(groupLength(exact, g), want, 0.05f * want) << kScaleGroupNames[size_t(g)];
		EXPECT_NEAR(groupLength(noisy, g), want, 0.05f * want) << kScaleGroupNames[size_t(g)];
	}
	printf("residual of the exact case %.1f mm (bone directions differ between subjects)\n", double(rms));
}

TEST(Calibration, AllocationFreeAndBounded)
{
	const BodyModelF base = defaultBodyModel().cast<float>();
	std::vector<CalibrationAnchor> anchors = anchorsOf(base);
	for (const int iterations : { 0, 2 }) {
		CalibrationConfig cc;
		cc.poseIterations = iterations;
		cc.alternations = 1; // allocation, not convergence: keep it short under ASan
		BodyCalibrator cal;
		ASSERT_TRUE(cal.init(base, anchors, cc));
		std::array<Eigen::Vector3f, BodyCalibrator::kMaxAnchors> observed{};
		std::array<float, BodyCalibrator::kMaxAnchors> w{};
		w.fill(1.f);
		Pose<float> p;
		p.theta[GThigh] = 0.3f;
		std::array<BoneFrame<float>, kNumSegments> bones;
		boneFrames(base, p, bones);
		for (size_t i = 0; i < anchors.size(); ++i)
			observed[i] = bones[size_t(anchors[i].segment)].rotation * (1.1f * anchors[i].mean) +
				      bones[size_t(anchors[i].segment)].origin;
		const long before = gAllocs.load();
		for (int f = 0; f < BodyCalibrator::kMaxFrames + 5; ++f)
			cal.addFrame(p, { observed.data(), anchors.size() }, { w.data(), anchors.size() });
		Scales k{};
		EXPECT_TRUE(cal.solve(k));
		EXPECT_EQ(gAllocs.load() - before, 0) << "poseIterations " << iterations;
		EXPECT_EQ(cal.frames(), BodyCalibrator::kMaxFrames);
		for (float v : k) {
			EXPECT_GE(v, cc.minScale);
			EXPECT_LE(v, cc.maxScale);
		}
	}
	// Bad configuration and capacities are refused.
	BodyCalibrator bad;
	EXPECT_FALSE(bad.init(base, { anchors.data(), 1 }));
	CalibrationConfig cc;
	cc.minScale = 0.f;
	EXPECT_FALSE(bad.init(base, anchors, cc));
}
