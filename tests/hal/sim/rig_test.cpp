// SPDX-License-Identifier: Apache-2.0
// common/rig.h: FileStorage load/save, validation messages, and projection
// against cv::projectPoints for every camera of the shipped rigs.
#include "pirouette/common/rig.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

using namespace pirouette;

namespace {

const std::string kRigs = std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/";

std::string tmpPath(const char *name) { return testing::TempDir() + "/hal_sim_rig_" + name; }

void writeText(const std::string &path, const std::string &text) { std::ofstream(path) << text; }

std::string readText(const std::string &path)
{
	std::ifstream in(path);
	std::stringstream s;
	s << in.rdbuf();
	return s.str();
}

cv::Mat eigenToCv(const Eigen::Matrix3d &m)
{
	cv::Mat out(3, 3, CV_64F);
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			out.at<double>(i, j) = m(i, j);
	return out;
}

// Projects points in the capture volume (and a bit beyond) with OpenCV and
// with both of our projections.
void checkRigAgainstOpenCv(const common::Rig &rig)
{
	cv::RNG rng(1234);
	for (const common::CameraCalibration &cam : rig.cameras) {
		std::vector<cv::Point3d> pts;
		for (int i = 0; i < 500; ++i)
			pts.emplace_back(rng.uniform(rig.volume.minMm.x(), rig.volume.maxMm.x()),
					 rng.uniform(rig.volume.minMm.y(), rig.volume.maxMm.y()),
					 rng.uniform(rig.volume.minMm.z(), rig.volume.maxMm.z()));
		cv::Mat rvec, dist(1, 5, CV_64F);
		cv::Rodrigues(eigenToCv(cam.R), rvec);
		const cv::Mat tvec = (cv::Mat_<double>(3, 1) << cam.T.x(), cam.T.y(), cam.T.z());
		for (int k = 0; k < 5; ++k)
			dist.at<double>(0, k) = cam.distortion[k];
		std::vector<cv::Point2d> ref;
		cv::projectPoints(pts, rvec, tvec, eigenToCv(cam.cameraMatrix), dist, ref);
		const common::Projector pj = cam.projector();
		double maxD = 0, maxF = 0;
		int inImage = 0;
		for (size_t i = 0; i < pts.size(); ++i) {
			Eigen::Vector2d px;
			ASSERT_TRUE(cam.project(Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z), px)) << cam.name;
			maxD = std::max({ maxD, std::abs(px.x() - ref[i].x), std::abs(px.y() - ref[i].y) });
			float u, v;
			ASSERT_TRUE(pj.project(static_cast<float>(pts[i].x), static_cast<float>(pts[i].y),
					       static_cast<float>(pts[i].z), u, v));
			maxF = std::max({ maxF, std::abs(u - ref[i].x), std::abs(v - ref[i].y) });
			inImage += pj.projectInImage(static_cast<float>(pts[i].x), static_cast<float>(pts[i].y),
						     static_cast<float>(pts[i].z), u, v);
		}
		EXPECT_LT(maxD, 1e-6) << cam.name << ": double projection vs cv::projectPoints (px)";
		EXPECT_LT(maxF, 2e-2) << cam.name << ": float projection vs cv::projectPoints (px)";
		// The capture volume should be mostly in view of every camera.
		EXPECT_GT(inImage, 350) << cam.name << ": points of the capture volume in the image (of 500)";
	}
}

} // namespace

TEST(Rig, ShippedRigsLoadAndMatchProjectPoints)
{
	for (const char *name : { "sim5.yaml", "sim4.yaml" }) {
		common::Rig rig;
		std::string err;
		ASSERT_TRUE(common::loadRig(kRigs + name, rig, &err).isOk()) << err;
		EXPECT_DOUBLE_EQ(rig.frameRateHz, 30.0);
		for (const auto &c : rig.cameras) {
			EXPECT_EQ(c.imageWidth, 320);
			EXPECT_EQ(c.imageHeight, 240);
		}
		checkRigAgainstOpenCv(rig);
	}
	common::Rig r5;
	ASSERT_TRUE(common::loadRig(kRigs + "sim5.yaml", r5).isOk());
	EXPECT_EQ(r5.cameraCount(), 5);
	common::Rig r4;
	ASSERT_TRUE(common::loadRig(kRigs + "sim4.yaml", r4).isOk());
	EXPECT_EQ(r4.cameraCount(), 4);
}

TEST(Rig, ReadableByPlainFileStorage)
{
	// What a Python user would do: cv2.FileStorage(...).getNode("cameras").at(0).getNode("R").mat()
	cv::FileStorage fs(kRigs + "sim5.yaml", cv::FileStorage::READ);
	ASSERT_TRUE(fs.isOpened());
	cv::Mat R, K, d, T;
	fs["cameras"][0]["R"] >> R;
	fs["cameras"][0]["camera_matrix"] >> K;
	fs["cameras"][0]["distortion_coefficients"] >> d;
	fs["cameras"][0]["T"] >> T;
	EXPECT_EQ(R.rows, 3);
	EXPECT_EQ(R.cols, 3);
	EXPECT_EQ(K.rows, 3);
	EXPECT_EQ(d.total(), 5u);
	EXPECT_EQ(T.total(), 3u);
	EXPECT_EQ(static_cast<int>(fs["cameras"][0]["image_width"]), 320);
}

TEST(Rig, SaveLoadRoundTrip)
{
	common::Rig rig;
	rig.frameRateHz = 25.0;
	rig.cameras.push_back(common::lookAtCamera("a", { 3000, 2000, 0 }, { 0, 900, 0 }, 640, 480, 55));
	rig.cameras.push_back(common::lookAtCamera("b", { 0, 2500, -3000 }, { 0, 900, 0 }, 320, 240, 70));
	rig.cameras[1].distortion << -0.2, 0.05, 0.001, -0.002, 0.01;
	rig.volume.minMm = { -1000, 0, -800 };
	rig.volume.maxMm = { 1000, 2000, 800 };
	const std::string path = tmpPath("roundtrip_rig.yaml");
	std::string err;
	ASSERT_TRUE(common::saveRig(path, rig, &err).isOk()) << err;
	common::Rig back;
	ASSERT_TRUE(common::loadRig(path, back, &err).isOk()) << err;
	ASSERT_EQ(back.cameraCount(), 2);
	EXPECT_DOUBLE_EQ(back.frameRateHz, 25.0);
	EXPECT_EQ(back.cameras[1].name, "b");
	EXPECT_EQ(back.cameras[0].imageWidth, 640);
	EXPECT_TRUE(back.cameras[1].distortion.isApprox(rig.cameras[1].distortion, 1e-15));
	EXPECT_TRUE(back.cameras[0].R.isApprox(rig.cameras[0].R, 1e-15));
	EXPECT_TRUE(back.cameras[0].T.isApprox(rig.cameras[0].T, 1e-15));
	EXPECT_TRUE(back.volume.minMm.isApprox(rig.volume.minMm));
	EXPECT_EQ(back.findCamera("b"), 1);
	EXPECT_EQ(back.findCamera("zz"), -1);
	// Saving again gives the same bytes (stable format).
	const std::string path2 = tmpPath("roundtrip_rig2.yaml");
	ASSERT_TRUE(common::saveRig(path2, back).isOk());
	EXPECT_EQ(readText(path), readText(path2));
}

TEST(Rig, LookAtAndRays)
{
	const auto c = common::lookAtCamera("c", { 0, 1000, -4000 }, { 0, 1000, 0 }, 320, 240, 60);
	EXPECT_TRUE(c.centreWorld().isApprox(Eigen::Vector3d(0, 1000, -4000)));
	Eigen::Vector2d px;
	ASSERT_TRUE(c.project({ 0, 1000, 0 }, px));
	EXPECT_NEAR(px.x(), 159.5, 1e-9);
	EXPECT_NEAR(px.y(), 119.5, 1e-9);
	// Y up in the world is up (smaller v) in the image.
	ASSERT_TRUE(c.project({ 0, 1500, 0 }, px));
	EXPECT_LT(px.y(), 119.5);
	// Undistort/pixelRay invert project (with distortion).
	common::CameraCalibration d = c;
	d.distortion << -0.25, 0.07, 0.001, -0.001, 0.0;
	const Eigen::Vector3d X(400, 1300, 200);
	ASSERT_TRUE(d.project(X, px));
	const Eigen::Vector3d ray = d.pixelRayWorld(px);
	const Eigen::Vector3d expect = (X - d.centreWorld()).normalized();
	EXPECT_LT((ray - expect).norm(), 1e-7);
	// Behind the camera.
	EXPECT_FALSE(c.project({ 0, 1000, -5000 }, px));
	float u, v;
	EXPECT_FALSE(c.projector().project(0, 1000, -5000, u, v));
}

TEST(Rig, ValidationNamesFileAndField)
{
	common::Rig good;
	ASSERT_TRUE(common::loadRig(kRigs + "sim5.yaml", good).isOk());
	std::string text = readText(kRigs + "sim5.yaml");
	struct Case {
		std::string find, replace, expectField;
	};
	const std::vector<Case> cases = {
		{ "frame_rate: 30.", "frame_rate: -1.", "frame_rate" },
		{ "frame_rate: 30.", "fps: 30.", "frame_rate" },
		{ "image_width: 320", "image_width: 0", "cameras[0].image_width" },
		{ "name: cam1", "name: cam0", "cameras[1].name" },
		{ "distortion_coefficients: !!opencv-matrix\n         rows: 1\n         cols: 5",
		  "distortion_coefficients: !!opencv-matrix\n         rows: 1\n         cols: 4",
		  "cameras[0].distortion_coefficients" },
	};
	for (const Case &c : cases) {
		std::string t = text;
		const size_t at = t.find(c.find);
		ASSERT_NE(at, std::string::npos) << c.find;
		t.replace(at, c.find.size(), c.replace);
		const std::string path = tmpPath("bad_rig.yaml");
		writeText(path, t);
		common::Rig r;
		std::string err;
		EXPECT_FALSE(common::loadRig(path, r, &err).isOk()) << c.replace;
		EXPECT_NE(err.find(path), std::string::npos) << err;
		EXPECT_NE(err.find(c.expectField), std::string::npos) << err;
	}
	// Not a rotation.
	common::Rig bad = good;
	bad.cameras[2].R(0, 0) *= -1.0;
	std::string err;
	EXPECT_FALSE(common::validateRig(bad, "mem", &err).isOk());
	EXPECT_NE(err.find("cameras[2].R"), std::string::npos) << err;
	// Missing file.
	common::Rig r;
	EXPECT_FALSE(common::loadRig(tmpPath("does_not_exist.yaml"), r, &err).isOk());
	EXPECT_NE(err.find("does_not_exist.yaml"), std::string::npos);
	// A failing save leaves nothing behind.
	EXPECT_FALSE(common::saveRig(tmpPath("no_such_dir/x.yaml"), good, &err).isOk());
}

// Finite but absurd values end in float overflow (UB) downstream: refused
// against physical ranges, with the field. Written by hand as a user would.
TEST(Rig, PhysicalRangesAreCheckedFloatSafely)
{
	const std::string text = readText(kRigs + "sim5.yaml");
	struct Case {
		std::string find, replace, expectField;
	};
	const std::vector<Case> cases = {
		{ "data: [ 0., 9.0927374702350744e+02, 4.2453764559781775e+03 ]", "data: [ 0., 1e300, 4.2e3 ]",
		  "cameras[0].T" },
		{ "data: [ -1.0000000000000001e-01, 2.0000000000000000e-02,", "data: [ 1e300, 2.0000000000000000e-02,",
		  "cameras[0].distortion_coefficients" },
		{ "-1.0000000000000000e-03, 8.0000000000000004e-04, 0. ]", "50., 8.0000000000000004e-04, 0. ]",
		  "cameras[0].distortion_coefficients" },
		{ "image_width: 320", "image_width: 1e30", "cameras[0].image_width" },
		{ "image_width: 320", "image_width: -1e30", "cameras[0].image_width" },
		{ "image_width: 320", "image_width: 320.5", "cameras[0].image_width" },
		{ "image_width: 320\n      image_height: 240", "image_width: 16384\n      image_height: 16384",
		  "cameras[0].image_width" },
		{ "image_width: 320\n      image_height: 240", "image_width: 4096\n      image_height: 4096",
		  "cameras[0].image_width" }, // each side fits, the pixel count does not
		{ "data: [ -1500., 0., -1500. ]", "data: [ -1e200, 0., -1500. ]", "volume_min" },
		// A declared shape is checked before decoding allocates rows x cols
		// (found by fuzz_rig: 1e9 rows timed out in the allocator).
		{ "volume_min: !!opencv-matrix\n   rows: 3", "volume_min: !!opencv-matrix\n   rows: 1000000000",
		  "volume_min: expected a 3x1 opencv-matrix" },
	};
	for (const Case &c : cases) {
		std::string t = text;
		const size_t at = t.find(c.find);
		ASSERT_NE(at, std::string::npos) << c.find;
		t.replace(at, c.find.size(), c.replace);
		const std::string path = tmpPath("range_rig.yaml");
		writeText(path, t);
		common::Rig r;
		std::string err;
		EXPECT_FALSE(common::loadRig(path, r, &err).isOk()) << c.replace;
		EXPECT_NE(err.find(c.expectField), std::string::npos) << c.replace << ": " << err;
	}
	// A whole number written as a real is fine.
	std::string t = text;
	t.replace(t.find("image_width: 320"), 16, "image_width: 320.");
	writeText(tmpPath("real_width.yaml"), t);
	common::Rig r;
	std::string err;
	EXPECT_TRUE(common::loadRig(tmpPath("real_width.yaml"), r, &err).isOk()) << err;
	EXPECT_EQ(r.cameras[0].imageWidth, 320);
	// The in-memory check has the same bounds (saveRig, sim configs).
	common::Rig big = r;
	big.cameras[1].cameraMatrix(0, 0) = 1e30;
	EXPECT_FALSE(common::validateRig(big, "mem", &err).isOk());
	EXPECT_NE(err.find("cameras[1].camera_matrix"), std::string::npos) << err;
}
