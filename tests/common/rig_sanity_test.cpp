// SPDX-License-Identifier: Apache-2.0
// common/rig_sanity.h through loadRig: rigs in metres or with an inverted
// pose are refused with the camera and the likely cause; rotation vectors and
// OpenCV's longer distortion vectors are read; the override works; the
// shipped rigs pass.
#include "pirouette/common/rig_sanity.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "pirouette/common/rig.h"

using namespace pirouette;

namespace {

const std::string kRigs = std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/";

std::string tmpPath(const std::string &name) { return testing::TempDir() + "/common_rig_sanity_" + name; }

cv::Mat toCv(const Eigen::MatrixXd &m)
{
	cv::Mat out(int(m.rows()), int(m.cols()), CV_64F);
	for (int i = 0; i < m.rows(); ++i)
		for (int j = 0; j < m.cols(); ++j)
			out.at<double>(i, j) = m(i, j);
	return out;
}

struct WriteOptions {
	bool rvec = false;              // R as a rotation vector (cv::Rodrigues)
	std::vector<double> distortion; // written as is when not empty
	int viewCheckTop = -1, viewCheckCam0 = -1;
};

// Writes `rig` the way an OpenCV tool would (cv::FileStorage).
std::string writeRig(const std::string &name, const common::Rig &rig, const WriteOptions &o = {})
{
	const std::string path = tmpPath(name);
	cv::FileStorage fs(path, cv::FileStorage::WRITE);
	fs << "frame_rate" << rig.frameRateHz;
	if (o.viewCheckTop >= 0)
		fs << "view_check" << o.viewCheckTop;
	fs << "volume_min" << toCv(rig.volume.minMm) << "volume_max" << toCv(rig.volume.maxMm);
	fs << "cameras"
	   << "[";
	for (size_t i = 0; i < rig.cameras.size(); ++i) {
		const common::CameraCalibration &c = rig.cameras[i];
		fs << "{"
		   << "name" << c.name << "image_width" << c.imageWidth << "image_height" << c.imageHeight;
		fs << "camera_matrix" << toCv(c.cameraMatrix);
		if (o.distortion.empty())
			fs << "distortion_coefficients" << toCv(c.distortion.transpose());
		else
			fs << "distortion_coefficients" << cv::Mat(o.distortion, true).reshape(1, 1);
		if (o.rvec) {
			cv::Mat rvec;
			cv::Rodrigues(toCv(c.R), rvec);
			fs << "R" << rvec;
		} else
			fs << "R" << toCv(c.R);
		fs << "T" << toCv(c.T);
		if (i == 0 && o.viewCheckCam0 >= 0)
			fs << "view_check" << o.viewCheckCam0;
		fs << "}";
	}
	fs << "]";
	return path;
}

common::Rig shipped(const char *name)
{
	common::Rig rig;
	std::string err;
	EXPECT_TRUE(common::loadRig(kRigs + name, rig, &err).isOk()) << err;
	return rig;
}

} // namespace

TEST(RigSanity, ShippedRigsPass)
{
	for (const char *name : { "sim4.yaml", "sim5.yaml" }) {
		const common::Rig rig = shipped(name);
		ASSERT_FALSE(rig.cameras.empty()) << name;
		for (const auto &cam : rig.cameras) {
			const common::CameraView v = common::viewOf(cam, rig.volume);
			EXPECT_TRUE(v.ok()) << name << " " << cam.name;
			EXPECT_GT(v.visible, v.total / 2) << name << " " << cam.name;
		}
	}
}

TEST(RigSanity, LookAtRigsPass)
{
	// What the synthetic rigs of the tests are built from: cameras around the
	// volume at 2.5 .. 6 m, aimed at its middle.
	common::Rig rig;
	for (int i = 0; i < 8; ++i) {
		const double a = i * M_PI / 4, d = 2500.0 + 500.0 * i;
		rig.cameras.push_back(common::lookAtCamera("c" + std::to_string(i),
							   { d * std::sin(a), 1200.0 + 200.0 * i, d * std::cos(a) },
							   { 0, 1000, 0 }, 320, 240, 70));
	}
	std::string err;
	EXPECT_TRUE(common::checkRigViews(rig, "lookat", &err).isOk()) << err;
}

TEST(RigSanity, MetresAreRefusedNamingCameraAndCause)
{
	common::Rig rig = shipped("sim5.yaml");
	rig.cameras[2].T /= 1000.0;
	const std::string path = writeRig("metres.yaml", rig);
	common::Rig out;
	std::string err;
	EXPECT_FALSE(common::loadRig(path, out, &err).isOk());
	EXPECT_NE(err.find("cameras[2] '" + rig.cameras[2].name + "'"), std::string::npos) << err;
	EXPECT_NE(err.find("inside the capture volume"), std::string::npos) << err;
	EXPECT_NE(err.find("T looks like metres"), std::string::npos) << err;
	EXPECT_NE(err.find("view_check: 0"), std::string::npos) << err;
	// Every camera in metres: the first is named.
	for (auto &c : rig.cameras)
		c.T /= 1000.0;
	EXPECT_FALSE(common::loadRig(writeRig("metres_all.yaml", rig), out, &err).isOk());
	EXPECT_NE(err.find("cameras[0]"), std::string::npos) << err;
	EXPECT_NE(err.find("T looks like metres"), std::string::npos) << err;
}

TEST(RigSanity, InvertedPoseIsRefusedNamingCameraAndCause)
{
	for (const char *name : { "sim4.yaml", "sim5.yaml" }) {
		common::Rig rig = shipped(name);
		for (auto &c : rig.cameras) { // camera-to-world: X_world = R X_cam + T
			const Eigen::Matrix3d R = c.R;
			c.R = R.transpose();
			c.T = -R.transpose() * c.T;
		}
		common::Rig out;
		std::string err;
		EXPECT_FALSE(common::loadRig(writeRig("inverted.yaml", rig), out, &err).isOk()) << name;
		// The first camera whose inverse does not view the volume is named
		// (an inverted camera can still view it: sim5's cam0, on the Z axis).
		size_t first = 0;
		while (first < rig.cameras.size() && common::viewOf(rig.cameras[first], rig.volume).ok())
			++first;
		ASSERT_LT(first, rig.cameras.size()) << name;
		EXPECT_NE(err.find("cameras[" + std::to_string(first) + "] '" + rig.cameras[first].name + "'"),
			  std::string::npos)
			<< err;
		EXPECT_NE(err.find("camera-to-world"), std::string::npos) << err;
		EXPECT_NE(err.find("R' = R^T, T' = -R^T T"), std::string::npos) << err;
		// Inverted and in metres.
		for (auto &c : rig.cameras)
			c.T /= 1000.0;
		EXPECT_FALSE(common::loadRig(writeRig("inverted_m.yaml", rig), out, &err).isOk()) << name;
		EXPECT_NE(err.find("camera-to-world pose with T in metres"), std::string::npos) << err;
	}
}

TEST(RigSanity, CameraLookingAwayGetsTheGenericHint)
{
	common::Rig rig = shipped("sim5.yaml");
	const Eigen::Vector3d eye = rig.cameras[1].centreWorld();
	rig.cameras[1] = common::lookAtCamera(rig.cameras[1].name, eye, 3.0 * eye, 320, 240, 60);
	common::Rig out;
	std::string err;
	EXPECT_FALSE(common::loadRig(writeRig("away.yaml", rig), out, &err).isOk());
	EXPECT_NE(err.find("cameras[1]"), std::string::npos) << err;
	EXPECT_NE(err.find("sees 0 of 125"), std::string::npos) << err;
	EXPECT_NE(err.find("behind the camera"), std::string::npos) << err;
}

TEST(RigSanity, OverrideSkipsTheCheck)
{
	common::Rig rig = shipped("sim5.yaml");
	rig.cameras[0].T /= 1000.0;
	common::Rig out;
	std::string err;
	WriteOptions cam;
	cam.viewCheckCam0 = 0;
	EXPECT_TRUE(common::loadRig(writeRig("override_cam.yaml", rig, cam), out, &err).isOk()) << err;
	EXPECT_FALSE(out.cameras[0].viewCheck);
	// saveRig keeps the override.
	ASSERT_TRUE(common::saveRig(tmpPath("override_saved.yaml"), out, &err).isOk()) << err;
	common::Rig back;
	EXPECT_TRUE(common::loadRig(tmpPath("override_saved.yaml"), back, &err).isOk()) << err;
	rig.cameras[1].T /= 1000.0; // not covered by camera 0's override
	EXPECT_FALSE(common::loadRig(writeRig("override_cam1.yaml", rig, cam), out, &err).isOk());
	EXPECT_NE(err.find("cameras[1]"), std::string::npos) << err;
	WriteOptions top;
	top.viewCheckTop = 0;
	EXPECT_TRUE(common::loadRig(writeRig("override_top.yaml", rig, top), out, &err).isOk()) << err;
	top.viewCheckTop = 2;
	EXPECT_FALSE(common::loadRig(writeRig("override_bad.yaml", rig, top), out, &err).isOk());
	EXPECT_NE(err.find("view_check: expected 0 or 1"), std::string::npos) << err;
}

TEST(RigSanity, RotationVectorsAreConvertedLikeCvRodrigues)
{
	const common::Rig rig = shipped("sim4.yaml");
	WriteOptions o;
	o.rvec = true;
	common::Rig out;
	std::string err;
	ASSERT_TRUE(common::loadRig(writeRig("rvec.yaml", rig, o), out, &err).isOk()) << err;
	for (size_t i = 0; i < rig.cameras.size(); ++i)
		EXPECT_LT((out.cameras[i].R - rig.cameras[i].R).cwiseAbs().maxCoeff(), 1e-12) << rig.cameras[i].name;
}

TEST(RigSanity, DistortionVectorsOfOpenCvLengths)
{
	const common::Rig rig = shipped("sim5.yaml");
	const auto &d = rig.cameras[0].distortion;
	common::Rig out;
	std::string err;
	for (int n : { 5, 8, 12, 14 }) {
		WriteOptions o;
		o.distortion.assign(size_t(n), 0.0);
		for (int k = 0; k < 5; ++k)
			o.distortion[size_t(k)] = d[k];
		ASSERT_TRUE(common::loadRig(writeRig("dist.yaml", rig, o), out, &err).isOk()) << n << ": " << err;
		EXPECT_EQ(out.cameras[0].distortion, d) << n;
		// A non-zero term beyond k3 is refused, naming OpenCV's model flag.
		if (n > 5) {
			o.distortion[size_t(n - 1)] = 0.01;
			EXPECT_FALSE(common::loadRig(writeRig("dist_x.yaml", rig, o), out, &err).isOk()) << n;
			EXPECT_NE(err.find(n == 8    ? "CALIB_RATIONAL_MODEL"
					   : n == 12 ? "CALIB_THIN_PRISM_MODEL"
						     : "CALIB_TILTED_MODEL"),
				  std::string::npos)
				<< err;
			EXPECT_NE(err.find("cameras[0].distortion_coefficients"), std::string::npos) << err;
		}
	}
	WriteOptions four;
	four.distortion = { d[0], d[1], d[2], d[3] };
	ASSERT_TRUE(common::loadRig(writeRig("dist4.yaml", rig, four), out, &err).isOk()) << err;
	EXPECT_EQ(out.cameras[0].distortion.head<4>(), d.head<4>());
	EXPECT_EQ(out.cameras[0].distortion[4], 0.0);
	WriteOptions six;
	six.distortion.assign(6, 0.0);
	EXPECT_FALSE(common::loadRig(writeRig("dist6.yaml", rig, six), out, &err).isOk());
	EXPECT_NE(err.find("N = 4, 5, 8, 12 or 14"), std::string::npos) << err;
}
