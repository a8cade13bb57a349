// SPDX-License-Identifier: Apache-2.0
#pragma once

// Rig calibration: N pinhole cameras with OpenCV's 5-term distortion model,
// extrinsics mapping world to camera, the rig's frame rate and the capture
// volume. Stored as OpenCV FileStorage YAML with the field names OpenCV's
// calibration tools write, so a real rig's calibration drops in:
//
//   %YAML:1.0
//   frame_rate: 30.
//   volume_min: !!opencv-matrix { rows: 3, cols: 1, dt: d, data: [...] }  # mm
//   volume_max: !!opencv-matrix ...
//   cameras:
//     - name: cam0
//       image_width: 320
//       image_height: 240
//       camera_matrix: !!opencv-matrix (3x3)
//       distortion_coefficients: !!opencv-matrix (1x5: k1 k2 p1 p2 k3)
//       R: !!opencv-matrix (3x3)   X_cam = R * X_world + T
//       T: !!opencv-matrix (3x1)   millimetres
//
// World frame: millimetres, Y up, floor at Y = 0 (the CMU convention the body
// model uses). Camera frame: OpenCV's (x right, y down, z forward).
//
// Loading happens at init (it allocates); projection is allocation-free and
// inline so voxel and render loops can call it per point.

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pirouette/common/status.h"

namespace pirouette::common {

// Float projector for hot loops (voxel carving, rendering, blob projection):
// world mm -> distorted pixel. Built from a CameraCalibration.
struct Projector {
	float r[9] = {}; // row-major R (world -> camera)
	float t[3] = {}; // mm
	float fx = 0.f, fy = 0.f, cx = 0.f, cy = 0.f, skew = 0.f;
	float k1 = 0.f, k2 = 0.f, p1 = 0.f, p2 = 0.f, k3 = 0.f;
	int width = 0, height = 0;
	float nearMm = 1.f; // points closer than this in front of the camera are rejected

	// World point -> camera frame (mm).
	inline void toCamera(float x, float y, float z, float &xc, float &yc, float &zc) const
	{
		xc = r[0] * x + r[1] * y + r[2] * z + t[0];
		yc = r[3] * x + r[4] * y + r[5] * z + t[1];
		zc = r[6] * x + r[7] * y + r[8] * z + t[2];
	}

	// Normalised (undistorted) image coordinates -> distorted pixel, the model
	// of cv::projectPoints with 5 coefficients.
	inline void distort(float xn, float yn, float &u, float &v) const
	{
		const float r2 = xn * xn + yn * yn;
		const float radial = 1.f + r2 * (k1 + r2 * (k2 + r2 * k3));
		const float xd = xn * radial + 2.f * p1 * xn * yn + p2 * (r2 + 2.f * xn * xn);
		const float yd = yn * radial + p1 * (r2 + 2.f * yn * yn) + 2.f * p2 * xn * yn;
		u = fx * xd + skew * yd + cx;
		v = fy * yd + cy;
	}

	// World point (mm) -> distorted pixel (u right, v down; pixel centres at
	// integers, OpenCV convention). Returns false when the point is behind or
	// too close to the camera; u, v are then unspecified. `depthMm` (optional)
	// receives the camera-frame z.
	inline bool project(float x, float y, float z, float &u, float &v, float *depthMm = nullptr) const
	{
		float xc, yc, zc;
		toCamera(x, y, z, xc, yc, zc);
		if (depthMm)
			*depthMm = zc;
		if (zc < nearMm)
			return false;
		const float iz = 1.f / zc;
		distort(xc * iz, yc * iz, u, v);
		return true;
	}

	// As project(), and also false when the pixel falls outside the image
	// (by more than `marginPx`).
	inline bool projectInImage(float x, float y, float z, float &u, float &v, float marginPx = 0.f) const
	{
		if (!project(x, y, z, u, v))
			return false;
		return u >= -0.5f - marginPx && v >= -0.5f - marginPx && u < width - 0.5f + marginPx &&
		       v < height - 0.5f + marginPx;
	}
};

struct CameraCalibration {
	std::string name;
	int imageWidth = 0;
	int imageHeight = 0;
	Eigen::Matrix3d cameraMatrix = Eigen::Matrix3d::Identity();                   // K: fx s cx; 0 fy cy; 0 0 1
	Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero(); // k1 k2 p1 p2 k3
	Eigen::Matrix3d R = Eigen::Matrix3d::Identity();                              // world -> camera rotation
	Eigen::Vector3d T = Eigen::Vector3d::Zero();                                  // world -> camera translation, mm
	bool viewCheck = true; // `view_check: 0` in the camera's map skips checkRigViews() (rig_sanity.h)

	// Camera centre in world mm: C = -R^T T.
	Eigen::Vector3d centreWorld() const { return -R.transpose() * T; }
	// Viewing direction (camera +z) in world coordinates.
	Eigen::Vector3d forwardWorld() const { return R.row(2).transpose(); }

	// Double-precision projection, same model as cv::projectPoints. False when
	// behind the camera.
	bool project(const Eigen::Vector3d &world, Eigen::Vector2d &pixel) const;
	// Distorted pixel -> normalised undistorted coordinates (x/z, y/z), by the
	// fixed-point iteration cv::undistortPoints uses.
	Eigen::Vector2d undistort(const Eigen::Vector2d &pixel, int iterations = 20) const;
	// Distorted pixel -> unit ray direction in world coordinates (from centreWorld()).
	Eigen::Vector3d pixelRayWorld(const Eigen::Vector2d &pixel) const;

	Projector projector() const;
};

// Axis-aligned capture volume in world mm (the region the subject may occupy;
// voxel grids span it).
struct CaptureVolume {
	Eigen::Vector3d minMm = Eigen::Vector3d(-1500.0, 0.0, -1500.0);
	Eigen::Vector3d maxMm = Eigen::Vector3d(1500.0, 2200.0, 1500.0);
};

struct Rig {
	static constexpr int kMaxCameras = 8; // compile-time capacity for fixed arrays downstream
	// Physical, float-safe ranges validateRig() enforces: every value stays
	// far from where float32 arithmetic downstream (projection, voxel
	// indices, distortion polynomials) overflows, and a camera's buffers stay
	// small enough to allocate (a 16384 x 16384 camera would need GBs).
	static constexpr int kMaxImageSide = 4096;              // pixels, width and height each
	static constexpr int64_t kMaxImagePixels = 4096 * 3072; // width x height
	static constexpr double kMaxDistanceMm = 1e5;           // |T|, volume corners: 100 m
	static constexpr double kMaxFocalPx = 1e6;              // fx, fy, |skew|
	static constexpr double kMaxRadialK = 1e3;              // |k1|, |k2|, |k3|
	static constexpr double kMaxTangentialP = 10.0;         // |p1|, |p2|

	std::vector<CameraCalibration> cameras;
	double frameRateHz = 30.0;
	CaptureVolume volume;
	bool viewCheck = true; // top-level `view_check: 0` skips checkRigViews() for every camera

	int cameraCount() const { return static_cast<int>(cameras.size()); }
	// Trigger period, rounded to ns. Frame k is exposed at k * 1e9 / rate
	// (computed from k, not accumulated, so long runs do not drift).
	int64_t framePeriodNs() const { return static_cast<int64_t>(std::llround(1e9 / frameRateHz)); }
	int64_t frameTimeNs(uint64_t k) const
	{
		return static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / frameRateHz));
	}
	int findCamera(const std::string &name) const; // index or -1
};

// Loads a rig from OpenCV FileStorage (YAML/XML/JSON by extension). On failure
// returns an error Status and, if `error` is given, a message naming the file
// and field and what was expected (e.g. "rig.yaml: cameras[2].R: expected a
// 3x3 rotation matrix (det +1), got det -0.98"). Validates sizes, positive
// focal lengths, principal point inside the image, orthonormal R, finite
// numbers, 1..kMaxCameras cameras, unique names, frame_rate > 0, volume min < max,
// and every value within the physical ranges above (image_width/height must be
// integers even when written as reals), then that every camera views the
// capture volume from a plausible place (checkRigViews(), rig_sanity.h:
// catches T in metres and an inverted pose).
//
// What OpenCV tools write is accepted where this model can use it:
//  - R as a 3x1 / 1x3 rotation vector (cv::solvePnP's, cv::calibrateCamera's
//    rvecs): converted with cv::Rodrigues, with a note in the log;
//  - distortion_coefficients with 4, 5, 8, 12 or 14 entries (OpenCV's
//    k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]): 4 means k3 = 0; the
//    terms beyond k3 (rational, thin-prism, tilted models) are accepted when
//    zero and refused otherwise, since projection here is the 5-term model.
// With `error`, the message goes there and nothing is logged (the caller
// reports it once); without, it is logged.
Status loadRig(const std::string &path, Rig &out, std::string *error = nullptr);
// Checks a Rig in memory (what loadRig checks after parsing). `source` names
// it in messages.
Status validateRig(const Rig &rig, const std::string &source, std::string *error = nullptr);
// Writes a rig that loadRig and cv::FileStorage read back. Writes to a
// temporary file next to `path` and renames, so a failure leaves no half file.
Status saveRig(const std::string &path, const Rig &rig, std::string *error = nullptr);

// Builds a camera looking from `eyeMm` at `targetMm` (world, Y up), with the
// given image size and horizontal field of view; no distortion. For synthetic
// rigs and tests.
CameraCalibration lookAtCamera(const std::string &name, const Eigen::Vector3d &eyeMm, const Eigen::Vector3d &targetMm,
			       int width, int height, double horizontalFovDeg);

} // namespace pirouette::common
