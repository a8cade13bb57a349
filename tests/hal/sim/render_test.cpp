// SPDX-License-Identifier: Apache-2.0
// The renderer against analytic silhouettes, occlusion order, determinism.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "sim_test_util.h"

using namespace pirouette;
using namespace pirouette::sim;
using namespace pirouette::sim::test;

namespace {

// Does the camera ray through a normalised image point hit a primitive?
// Computed independently of the renderer, in double: an ellipsoid's
// silhouette is the conic d^T (q q^T - q44 Q33) d >= 0 of its quadric Q
// (camera frame); a capsule is hit iff the ray passes within r of its
// segment (exact ray-segment distance, closed form). Set up once per
// (camera, primitive); the per-pixel test is plain arithmetic (fast under ASan).
struct AnalyticPrimitive {
	bool ellipsoid = false;
	double C[9] = {};                   // conic, row-major
	double a[3] = {}, b[3] = {}, r = 0; // capsule, camera frame

	AnalyticPrimitive(const common::CameraCalibration &cam, const Primitive &p)
	{
		if (p.kind == Primitive::Kind::Ellipsoid) {
			ellipsoid = true;
			Eigen::Matrix3d A; // rows: axes in camera frame
			for (int k = 0; k < 3; ++k)
				A.row(k) =
					(cam.R * Eigen::Vector3d(p.axes[3 * k], p.axes[3 * k + 1], p.axes[3 * k + 2]))
						.transpose();
			const Eigen::Vector3d c = cam.R * Eigen::Vector3d(p.a[0], p.a[1], p.a[2]) + cam.T;
			const Eigen::Vector3d rr(p.radii[0], p.radii[1], p.radii[2]);
			// Q33 = A^T diag(1/r^2) A, q = -Q33 c, q44 = c^T Q33 c - 1.
			const Eigen::Matrix3d Q33 = A.transpose() * rr.cwiseInverse().cwiseAbs2().asDiagonal() * A;
			const Eigen::Vector3d q = -Q33 * c;
			const double q44 = c.dot(Q33 * c) - 1.0;
			const Eigen::Matrix3d Cm = q * q.transpose() - q44 * Q33;
			for (int i = 0; i < 3; ++i)
				for (int j = 0; j < 3; ++j)
					C[3 * i + j] = Cm(i, j);
			return;
		}
		const Eigen::Vector3d ca = cam.R * Eigen::Vector3d(p.a[0], p.a[1], p.a[2]) + cam.T;
		const Eigen::Vector3d cb = cam.R * Eigen::Vector3d(p.b[0], p.b[1], p.b[2]) + cam.T;
		for (int k = 0; k < 3; ++k) {
			a[k] = ca[k];
			b[k] = cb[k];
		}
		r = p.radii[0];
	}

	static double dot(const double *x, const double *y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; }

	bool hit(double x, double y) const
	{
		if (ellipsoid) {
			const double d[3] = { x, y, 1.0 };
			double v = 0;
			for (int i = 0; i < 3; ++i)
				for (int j = 0; j < 3; ++j)
					v += d[i] * C[3 * i + j] * d[j];
			return v >= 0.0;
		}
		const double n = std::sqrt(x * x + y * y + 1.0);
		const double u[3] = { x / n, y / n, 1.0 / n };
		const double e[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
		// Squared distance between ray point t u (t >= 0) and segment point a + s e (s in [0, 1]):
		// a convex quadratic on a box; its minimum is the interior stationary point or on an edge.
		auto dist2 = [&](double s, double t) {
			const double w[3] = { a[0] + s * e[0] - t * u[0], a[1] + s * e[1] - t * u[1],
					      a[2] + s * e[2] - t * u[2] };
			return dot(w, w);
		};
		const double ee = dot(e, e), eu = dot(e, u), ae = dot(a, e), au = dot(a, u);
		double best = 1e300;
		const double det = ee - eu * eu; // |u| = 1
		if (det > 1e-12) {
			const double s = (eu * au - ae) / det;
			const double t = au + s * eu;
			if (s >= 0 && s <= 1 && t >= 0)
				best = dist2(s, t);
		}
		best = std::min(best, dist2(0.0, std::max(0.0, au)));      // s = 0
		best = std::min(best, dist2(1.0, std::max(0.0, au + eu))); // s = 1
		if (ee > 0)
			best = std::min(best, dist2(std::clamp(-ae / ee, 0.0, 1.0), 0.0)); // t = 0
		return best <= r * r;
	}
};

// Analytic subject mask of a scene (union of subject primitives; ignores
// floor and occluders, so tests keep the subject clear of those).
std::vector<uint8_t> analyticMask(const common::CameraCalibration &cam, const Scene &scene)
{
	const int w = cam.imageWidth, h = cam.imageHeight;
	std::vector<cv::Point2d> px, nrm;
	for (int v = 0; v < h; ++v)
		for (int u = 0; u < w; ++u)
			px.emplace_back(u, v);
	cv::Mat K(3, 3, CV_64F), dist(1, 5, CV_64F);
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			K.at<double>(i, j) = cam.cameraMatrix(i, j);
	for (int k = 0; k < 5; ++k)
		dist.at<double>(0, k) = cam.distortion[k];
	cv::undistortPoints(px, nrm, K, dist, cv::noArray(), cv::noArray(),
			    cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
	std::vector<AnalyticPrimitive> prims;
	for (int k = 0; k < scene.count; ++k)
		if (scene.prims[k].subject)
			prims.emplace_back(cam, scene.prims[k]);
	std::vector<uint8_t> mask(px.size(), 0);
	for (size_t i = 0; i < px.size(); ++i)
		for (const AnalyticPrimitive &p : prims)
			if (p.hit(nrm[i].x, nrm[i].y)) {
				mask[i] = 255;
				break;
			}
	return mask;
}

double iou(const uint8_t *a, const uint8_t *b, size_t n)
{
	size_t inter = 0, uni = 0;
	for (size_t i = 0; i < n; ++i) {
		inter += a[i] && b[i];
		uni += a[i] || b[i];
	}
	return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
}

// Renders one non-background slot and returns each camera's frame copy and mask.
struct Shot {
	std::vector<std::vector<uint8_t>> rgb, mask;
	std::vector<hal::FrameBuffer> frames;
};

Shot shoot(SimWorld &world, uint64_t slot)
{
	Shot s;
	s.rgb.resize(static_cast<size_t>(world.cameraCount()));
	s.mask.resize(static_cast<size_t>(world.cameraCount()));
	s.frames.resize(static_cast<size_t>(world.cameraCount()));
	for (;;) {
		hal::TriggerEdge e;
		EXPECT_TRUE(world.trigger().waitEdge(e, 2000 * kMs).isOk());
		for (int i = 0; i < world.cameraCount(); ++i) {
			hal::FrameBuffer f;
			EXPECT_TRUE(world.camera(i).dequeue(f, 100 * kMs).isOk());
			if (e.seq == slot) {
				s.rgb[static_cast<size_t>(i)].assign(f.data, f.data + f.bytes);
				const uint8_t *m = world.camera(i).maskOf(f);
				if (m)
					s.mask[static_cast<size_t>(i)].assign(m, m + f.width * f.height);
				s.frames[static_cast<size_t>(i)] = f;
			}
			EXPECT_TRUE(world.camera(i).release(f).isOk());
		}
		if (e.seq >= slot)
			return s;
	}
}

constexpr double kIouThreshold = 0.97; // stated: rendered vs analytic silhouette

// Renders `src` on 3 distorted 160x120 cameras and compares each mask with
// the analytic silhouette (IoU >= kIouThreshold, and a sizeable silhouette).
void checkMasksAgainstAnalytic(StaticSource &src, const char *what)
{
	SimWorld world;
	SimConfig cfg;
	cfg.backgroundFrames = 0;
	const common::Rig rig = smallRig(3, 160, 120);
	ASSERT_TRUE(world.init(rig, cfg, &src).isOk());
	world.setRenderMasks(true);
	startAll(world);
	const Shot s = shoot(world, 0);
	for (int i = 0; i < 3; ++i) {
		const auto truth = analyticMask(rig.cameras[static_cast<size_t>(i)], src.scene);
		const auto &mask = s.mask[static_cast<size_t>(i)];
		const double v = iou(truth.data(), mask.data(), truth.size());
		size_t area = 0, differ = 0;
		for (size_t k = 0; k < truth.size(); ++k) {
			area += truth[k] != 0;
			differ += (truth[k] != 0) != (mask[k] != 0);
		}
		EXPECT_GT(area, 300u) << what << " camera " << i; // ~400-600 px at 160x120
		EXPECT_GE(v, kIouThreshold) << what << " camera " << i;
		printf("%s silhouette camera %d: IoU %.4f, %zu of %zu px differ\n", what, i, v, differ, area);
	}
}

} // namespace

TEST(SimRender, SphereAndEllipsoidMatchAnalyticSilhouette)
{
	StaticSource src;
	const uint8_t col[3] = { 200, 40, 40 };
	const float c1[3] = { 200.f, 1100.f, -150.f };
	src.scene.add(Primitive::sphere(c1, 260.f, col));
	const float c2[3] = { -350.f, 800.f, 250.f };
	const float ax[9] = { 0.8f, 0.6f, 0.f, -0.6f, 0.8f, 0.f, 0.f, 0.f, 1.f };
	const float r2[3] = { 320.f, 140.f, 200.f };
	src.scene.add(Primitive::ellipsoid(c2, ax, r2, col));
	checkMasksAgainstAnalytic(src, "sphere+ellipsoid");
}

TEST(SimRender, BodyMasksMatchAnalyticSilhouettes)
{
	StaticSource src;
	Skeleton sk = standingPose(150.0, -100.0, 0.7);
	for (auto &p : sk.p)
		p[1] += 60.f; // keep the feet clear of the floor (the analytic mask ignores it)
	buildBody(sk, BodyShape(), src.scene);
	checkMasksAgainstAnalytic(src, "body");
}

TEST(SimRender, NearerPrimitiveOccludesFartherOne)
{
	// Camera 0 sits at +X looking at the origin: a red sphere near the camera
	// in front of a large blue one.
	StaticSource src;
	const uint8_t red[3] = { 250, 0, 0 }, blue[3] = { 0, 0, 250 };
	const float far[3] = { 0.f, 950.f, 0.f }, nearC[3] = { 1500.f, 1300.f, 0.f };
	src.scene.add(Primitive::sphere(far, 500.f, blue));
	src.scene.add(Primitive::sphere(nearC, 150.f, red));
	SimWorld world;
	SimConfig cfg;
	cfg.backgroundFrames = 0;
	cfg.noiseSigma = 0.0;
	cfg.shadows = false;
	const common::Rig rig = smallRig(1, 160, 120);
	ASSERT_TRUE(world.init(rig, cfg, &src).isOk());
	startAll(world);
	const Shot s = shoot(world, 0);
	const common::CameraCalibration &cam = rig.cameras[0];
	Eigen::Vector2d px;
	ASSERT_TRUE(cam.project({ nearC[0], nearC[1], nearC[2] }, px));
	const size_t idx =
		(static_cast<size_t>(std::lround(px.y())) * 160 + static_cast<size_t>(std::lround(px.x()))) * 3;
	EXPECT_GT(s.rgb[0][idx], 100); // red channel: the near sphere is visible
	EXPECT_LT(s.rgb[0][idx + 2], 30);
	// Swap the order in the list: still the near one wins (depth test, not painter's).
	std::swap(src.scene.prims[0], src.scene.prims[1]);
	const Shot s2 = shoot(world, 1);
	EXPECT_EQ(s.rgb[0], s2.rgb[0]);
}

TEST(SimRender, SameSeedIsByteIdenticalDifferentSeedIsNot)
{
	auto run = [](uint64_t seed) {
		WalkerSource src;
		SimWorld world;
		SimConfig cfg;
		cfg.seed = seed;
		cfg.backgroundFrames = 1;
		cfg.noiseSigma = 3.0;
		cfg.illuminationDrift = 0.05;
		cfg.cameras.resize(2);
		cfg.cameras[0].jitterUs = 200;
		cfg.cameras[1].dropProbability = 0.3;
		EXPECT_TRUE(world.init(smallRig(2, 64, 48), cfg, &src).isOk());
		startAll(world);
		std::vector<uint8_t> bytes;
		std::vector<int64_t> times;
		for (int f = 0; f < 8; ++f) {
			hal::TriggerEdge e;
			EXPECT_TRUE(world.trigger().waitEdge(e, 2000 * kMs).isOk());
			for (int i = 0; i < 2; ++i) {
				hal::FrameBuffer fb;
				if (!world.camera(i).dequeue(fb, 25 * kMs).isOk())
					continue;
				bytes.insert(bytes.end(), fb.data, fb.data + fb.bytes);
				times.push_back(fb.exposureMidNs);
				times.push_back(static_cast<int64_t>(fb.triggerSeq));
				EXPECT_TRUE(world.camera(i).release(fb).isOk());
			}
		}
		return std::make_pair(bytes, times);
	};
	const auto a = run(7), b = run(7), c = run(8);
	EXPECT_FALSE(a.first.empty());
	EXPECT_EQ(a.first, b.first);
	EXPECT_EQ(a.second, b.second);
	EXPECT_NE(a.first, c.first);
}

TEST(SimRender, FormatsAndZeroCopyBuffers)
{
	StaticSource src;
	SimWorld world;
	SimConfig cfg;
	cfg.backgroundFrames = 0;
	cfg.noiseSigma = 0.0;
	ASSERT_TRUE(world.init(smallRig(1, 64, 48), cfg, &src).isOk());
	startAll(world, hal::PixelFormat::Grey, 2);
	hal::TriggerEdge e;
	ASSERT_TRUE(world.trigger().waitEdge(e, 2000 * kMs).isOk());
	hal::FrameBuffer f;
	ASSERT_TRUE(world.camera(0).dequeue(f, 100 * kMs).isOk());
	EXPECT_EQ(f.format, hal::PixelFormat::Grey);
	EXPECT_EQ(f.bytes, 64u * 48u);
	EXPECT_EQ(f.stride, 64u);
	const uint8_t *first = f.data;
	ASSERT_TRUE(world.camera(0).release(f).isOk());
	EXPECT_FALSE(world.camera(0).release(f).isOk()); // double release is refused
	// Buffers are reused, not reallocated: the pointers cycle through the pool.
	std::set<const uint8_t *> seen;
	for (int k = 0; k < 6; ++k) {
		ASSERT_TRUE(world.trigger().waitEdge(e, 2000 * kMs).isOk());
		ASSERT_TRUE(world.camera(0).dequeue(f, 100 * kMs).isOk());
		seen.insert(f.data);
		ASSERT_TRUE(world.camera(0).release(f).isOk());
	}
	EXPECT_LE(seen.size(), 2u);
	EXPECT_TRUE(seen.count(first) || seen.size() == 2u);
	// Wrong size is refused by configure.
	SimWorld w2;
	ASSERT_TRUE(w2.init(smallRig(1, 64, 48), cfg, &src).isOk());
	hal::CameraConfig bad;
	bad.width = 320;
	bad.height = 240;
	EXPECT_FALSE(w2.camera(0).configure(bad).isOk());
}
