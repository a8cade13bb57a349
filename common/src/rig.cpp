// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/rig.h"

#include <cmath>
#include <cstdio>
#include <set>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>

#include "pirouette/common/config_reader.h"
#include "pirouette/common/cv_error.h"
#include "pirouette/common/log.h"
#include "pirouette/common/rig_sanity.h"

namespace pirouette::common {

bool CameraCalibration::project(const Eigen::Vector3d &world, Eigen::Vector2d &pixel) const
{
	const Eigen::Vector3d c = R * world + T;
	if (c.z() <= 0.0)
		return false;
	const double xn = c.x() / c.z(), yn = c.y() / c.z();
	const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3], k3 = distortion[4];
	const double r2 = xn * xn + yn * yn;
	const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
	const double xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
	const double yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
	pixel.x() = cameraMatrix(0, 0) * xd + cameraMatrix(0, 1) * yd + cameraMatrix(0, 2);
	pixel.y() = cameraMatrix(1, 1) * yd + cameraMatrix(1, 2);
	return true;
}

Eigen::Vector2d CameraCalibration::undistort(const Eigen::Vector2d &pixel, int iterations) const
{
	const double fx = cameraMatrix(0, 0), fy = cameraMatrix(1, 1), s = cameraMatrix(0, 1);
	const double cx = cameraMatrix(0, 2), cy = cameraMatrix(1, 2);
	const double yd = (pixel.y() - cy) / fy;
	const double xd = (pixel.x() - cx - s * yd) / fx;
	const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3], k3 = distortion[4];
	double x = xd, y = yd;
	// Same fixed-point scheme as cv::undistortPoints.
	for (int i = 0; i < iterations; ++i) {
		const double r2 = x * x + y * y;
		const double icdist = 1.0 / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)));
		const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
		const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
		x = (xd - dx) * icdist;
		y = (yd - dy) * icdist;
	}
	return { x, y };
}

Eigen::Vector3d CameraCalibration::pixelRayWorld(const Eigen::Vector2d &pixel) const
{
	const Eigen::Vector2d n = undistort(pixel);
	return (R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

Projector CameraCalibration::projector() const
{
	Projector p;
	for (int i = 0; i < 3; ++i) {
		for (int j = 0; j < 3; ++j)
			p.r[3 * i + j] = static_cast<float>(R(i, j));
		p.t[i] = static_cast<float>(T[i]);
	}
	p.fx = static_cast<float>(cameraMatrix(0, 0));
	p.fy = static_cast<float>(cameraMatrix(1, 1));
	p.cx = static_cast<float>(cameraMatrix(0, 2));
	p.cy = static_cast<float>(cameraMatrix(1, 2));
	p.skew = static_cast<float>(cameraMatrix(0, 1));
	p.k1 = static_cast<float>(distortion[0]);
	p.k2 = static_cast<float>(distortion[1]);
	p.p1 = static_cast<float>(distortion[2]);
	p.p2 = static_cast<float>(distortion[3]);
	p.k3 = static_cast<float>(distortion[4]);
	p.width = imageWidth;
	p.height = imageHeight;
	return p;
}

int Rig::findCamera(const std::string &name) const
{
	for (size_t i = 0; i < cameras.size(); ++i)
		if (cameras[i].name == name)
			return static_cast<int>(i);
	return -1;
}

namespace {

// With `error` the caller reports the message (once); without, it is logged.
Status fail(std::string *error, const std::string &msg, const char *what)
{
	if (error)
		*error = msg;
	else
		PLOG(Camera, Error, "%s", msg.c_str());
	return Status::error(-EINVAL, what);
}

std::string fmt(const char *f, double a = 0, double b = 0, double c = 0)
{
	char buf[256];
	snprintf(buf, sizeof(buf), f, a, b, c);
	return buf;
}

// Reads an opencv-matrix of exactly rows x cols into `out` (row-major); a
// 5x1 distortion vector is also accepted for 1x5 (calibration tools write both).
bool readMatrix(const cv::FileNode &node, int rows, int cols, double *out, std::string &why)
{
	if (node.empty() || node.isNone()) {
		why = "missing";
		return false;
	}
	// The declared shape first: decoding an opencv-matrix allocates
	// rows x cols before reading its data (a hostile 1e9 x 1e9 would).
	if (node.isMap()) {
		const cv::FileNode r = node["rows"], c = node["cols"];
		const bool shapeOk = r.isInt() && c.isInt() &&
				     ((int(r) == rows && int(c) == cols) ||
				      ((rows == 1 || cols == 1) && int(r) == cols && int(c) == rows));
		if (!shapeOk) {
			why = fmt("expected a %gx%g opencv-matrix", rows, cols);
			return false;
		}
	}
	cv::Mat m;
	try {
		node >> m;
	} catch (const std::exception &e) { // cv::Exception, or the parser's std::length_error / bad_alloc
		why = "not an opencv-matrix (" + exceptionText(e) + ")";
		return false;
	}
	if (m.empty()) {
		why = "not an opencv-matrix";
		return false;
	}
	const bool transposedOk = (rows == 1 || cols == 1) && m.rows == cols && m.cols == rows;
	if (!((m.rows == rows && m.cols == cols) || transposedOk) || m.channels() != 1) {
		why = fmt("expected a %gx%g matrix, got ", rows, cols) + std::to_string(m.rows) + "x" +
		      std::to_string(m.cols);
		return false;
	}
	cv::Mat d;
	m.convertTo(d, CV_64F);
	for (int i = 0; i < rows * cols; ++i)
		out[i] = d.at<double>(i / d.cols, i % d.cols);
	return true;
}

// The declared rows x cols of an opencv-matrix node (0 x 0 when not one).
void declaredShape(const cv::FileNode &node, int &rows, int &cols)
{
	rows = cols = 0;
	if (node.isMap() && node["rows"].isInt() && node["cols"].isInt()) {
		rows = int(node["rows"]);
		cols = int(node["cols"]);
	}
}

// OpenCV's 4, 5, 8, 12 or 14 distortion coefficients into the 5-term model.
bool readDistortion(const cv::FileNode &node, Eigen::Matrix<double, 5, 1> &out, std::string &why)
{
	int rows = 0, cols = 0;
	declaredShape(node, rows, cols);
	const int n = rows * cols;
	if (!(rows == 1 || cols == 1) || !(n == 4 || n == 5 || n == 8 || n == 12 || n == 14)) {
		if (!node.isMap()) {
			double v[5];
			if (!readMatrix(node, 1, 5, v, why))
				return false;
		}
		why = "expected a 1xN or Nx1 opencv-matrix with N = 4, 5, 8, 12 or 14 (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 "
		      "s3 s4 [tx ty]]]]), got " +
		      std::to_string(rows) + "x" + std::to_string(cols);
		return false;
	}
	double v[14] = {};
	if (!readMatrix(node, 1, n, v, why))
		return false;
	out.setZero();
	for (int k = 0; k < std::min(n, 5); ++k)
		out[k] = v[k];
	static const char *const kNames[14] = { "k1", "k2", "p1", "p2", "k3", "k4", "k5",
						"k6", "s1", "s2", "s3", "s4", "tx", "ty" };
	for (int k = 5; k < n; ++k)
		if (v[k] != 0.0) {
			const char *model = k < 8    ? "rational model (CALIB_RATIONAL_MODEL)"
					    : k < 12 ? "thin-prism model (CALIB_THIN_PRISM_MODEL)"
						     : "tilted model (CALIB_TILTED_MODEL)";
			why = std::string(kNames[k]) + " = " + fmt("%g", v[k]) + " is non-zero: OpenCV's " + model +
			      " is not supported, only k1 k2 p1 p2 k3 (recalibrate without that flag, or zero the "
			      "terms beyond k3 if they are negligible)";
			return false;
		}
	return true;
}

// R as a 3x3 matrix, or as a rotation vector (3x1 / 1x3) converted with
// the cv::Rodrigues formula. `converted` says which.
bool readRotation(const cv::FileNode &node, Eigen::Matrix3d &out, bool &converted, std::string &why)
{
	int rows = 0, cols = 0;
	declaredShape(node, rows, cols);
	converted = (rows == 3 && cols == 1) || (rows == 1 && cols == 3);
	double v[9];
	if (!converted) {
		if (!readMatrix(node, 3, 3, v, why)) {
			why += " (a 3x3 rotation matrix, or a 3x1 rotation vector)";
			return false;
		}
		out = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v);
		return true;
	}
	if (!readMatrix(node, 3, 1, v, why))
		return false;
	for (double x : { v[0], v[1], v[2] })
		if (!std::isfinite(x) || std::abs(x) > 1e3) {
			why = "rotation vector: expected finite angles (rad), got " + fmt("%g %g %g", v[0], v[1], v[2]);
			return false;
		}
	// cv::Rodrigues' convention: axis = r / |r|, angle = |r| (the box links
	// no calib3d, so Eigen does the conversion).
	const Eigen::Vector3d r(v[0], v[1], v[2]);
	const double angle = r.norm();
	out = angle < 1e-300 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
	return true;
}

bool readNumber(const cv::FileNode &node, double &out)
{
	if (node.empty() || node.isNone() || !(node.isReal() || node.isInt()))
		return false;
	out = static_cast<double>(node);
	return true;
}

cv::Mat toMat(const double *v, int rows, int cols)
{
	cv::Mat m(rows, cols, CV_64F);
	for (int i = 0; i < rows * cols; ++i)
		m.at<double>(i / cols, i % cols) = v[i];
	return m;
}

} // namespace

Status validateRig(const Rig &rig, const std::string &source, std::string *error)
{
	if (rig.cameras.empty() || rig.cameraCount() > Rig::kMaxCameras)
		return fail(error,
			    source + ": cameras: expected 1.." + std::to_string(Rig::kMaxCameras) + " cameras, got " +
				    std::to_string(rig.cameras.size()),
			    "rig: camera count");
	if (!(rig.frameRateHz > 0.0 && rig.frameRateHz < 10000.0))
		return fail(error,
			    source + ": frame_rate: expected a rate in (0, 10000) Hz, got " +
				    std::to_string(rig.frameRateHz),
			    "rig: frame_rate");
	for (int a = 0; a < 3; ++a)
		if (!(rig.volume.minMm[a] < rig.volume.maxMm[a]))
			return fail(error, source + ": volume_min/volume_max: expected min < max on every axis",
				    "rig: volume");
	if (!(rig.volume.minMm.cwiseAbs().maxCoeff() <= Rig::kMaxDistanceMm &&
	      rig.volume.maxMm.cwiseAbs().maxCoeff() <= Rig::kMaxDistanceMm))
		return fail(error,
			    source + fmt(": volume_min/volume_max: expected coordinates within +-%g mm",
					 Rig::kMaxDistanceMm),
			    "rig: volume");
	std::set<std::string> names;
	for (size_t i = 0; i < rig.cameras.size(); ++i) {
		const CameraCalibration &c = rig.cameras[i];
		const std::string f = source + ": cameras[" + std::to_string(i) + "].";
		if (c.name.empty())
			return fail(error, f + "name: expected a non-empty string", "rig: camera name");
		if (!names.insert(c.name).second)
			return fail(error, f + "name: duplicate camera name '" + c.name + "'", "rig: camera name");
		if (c.imageWidth <= 0 || c.imageHeight <= 0 || c.imageWidth > Rig::kMaxImageSide ||
		    c.imageHeight > Rig::kMaxImageSide || int64_t(c.imageWidth) * c.imageHeight > Rig::kMaxImagePixels)
			return fail(error,
				    f + "image_width/image_height: expected 1.." + std::to_string(Rig::kMaxImageSide) +
					    " each and at most " + std::to_string(Rig::kMaxImagePixels) +
					    " pixels, got " + std::to_string(c.imageWidth) + "x" +
					    std::to_string(c.imageHeight),
				    "rig: image size");
		const Eigen::Matrix3d &K = c.cameraMatrix;
		if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0) || K(1, 0) != 0 || K(2, 0) != 0 ||
		    K(2, 1) != 0 || K(2, 2) != 1)
			return fail(error, f + "camera_matrix: expected [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0",
				    "rig: camera_matrix");
		if (!(K(0, 0) <= Rig::kMaxFocalPx && K(1, 1) <= Rig::kMaxFocalPx &&
		      std::abs(K(0, 1)) <= Rig::kMaxFocalPx))
			return fail(error,
				    f + fmt("camera_matrix: expected fx, fy and |s| <= %g px, got fx %g fy %g",
					    Rig::kMaxFocalPx, K(0, 0), K(1, 1)),
				    "rig: camera_matrix");
		if (K(0, 2) < 0 || K(0, 2) > c.imageWidth || K(1, 2) < 0 || K(1, 2) > c.imageHeight)
			return fail(error,
				    f + "camera_matrix: principal point " + fmt("(%g, %g)", K(0, 2), K(1, 2)) +
					    " outside the image",
				    "rig: camera_matrix");
		const auto &d = c.distortion;
		if (!d.allFinite() || !(std::abs(d[0]) <= Rig::kMaxRadialK && std::abs(d[1]) <= Rig::kMaxRadialK &&
					std::abs(d[4]) <= Rig::kMaxRadialK && std::abs(d[2]) <= Rig::kMaxTangentialP &&
					std::abs(d[3]) <= Rig::kMaxTangentialP))
			return fail(
				error,
				f + fmt("distortion_coefficients: expected finite k1 k2 p1 p2 k3 with |k| <= %g and "
					"|p| <= %g",
					Rig::kMaxRadialK, Rig::kMaxTangentialP),
				"rig: distortion_coefficients");
		const double orth = (c.R * c.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
		const double det = c.R.determinant();
		if (!c.R.allFinite() || orth > 1e-4 || std::abs(det - 1.0) > 1e-4)
			return fail(error,
				    f + "R: expected a 3x3 rotation matrix (orthonormal, det +1), got det " +
					    fmt("%.6g, max |R R^T - I| %.3g", det, orth),
				    "rig: R");
		if (!c.T.allFinite() || !(c.T.cwiseAbs().maxCoeff() <= Rig::kMaxDistanceMm))
			return fail(error, f + fmt("T: expected finite numbers within +-%g mm", Rig::kMaxDistanceMm),
				    "rig: T");
	}
	return Status::ok();
}

Status loadRig(const std::string &path, Rig &out, std::string *error)
{
	ConfigReader reader;
	if (!reader.open(path, "rig (OpenCV FileStorage)"))
		return fail(error, reader.error(), "rig: cannot open");
	const cv::FileNode fs = reader.root();
	Rig rig;
	std::string why;
	try {
		if (!readNumber(fs["frame_rate"], rig.frameRateHz))
			return fail(error, path + ": frame_rate: expected a number (Hz)", "rig: frame_rate");
		double v[9];
		if (!fs["volume_min"].empty()) {
			if (!readMatrix(fs["volume_min"], 3, 1, v, why))
				return fail(error, path + ": volume_min: " + why, "rig: volume_min");
			rig.volume.minMm = Eigen::Vector3d(v[0], v[1], v[2]);
		}
		if (!fs["volume_max"].empty()) {
			if (!readMatrix(fs["volume_max"], 3, 1, v, why))
				return fail(error, path + ": volume_max: " + why, "rig: volume_max");
			rig.volume.maxMm = Eigen::Vector3d(v[0], v[1], v[2]);
		}
		if (!fs["view_check"].empty()) {
			double on = 1;
			if (!readNumber(fs["view_check"], on) || !(on == 0 || on == 1))
				return fail(error, path + ": view_check: expected 0 or 1", "rig: view_check");
			rig.viewCheck = on != 0;
		}
		const cv::FileNode cams = fs["cameras"];
		if (cams.empty() || !cams.isSeq())
			return fail(error, path + ": cameras: expected a sequence of camera maps", "rig: cameras");
		int i = 0;
		for (auto it = cams.begin(); it != cams.end(); ++it, ++i) {
			const cv::FileNode n = *it;
			const std::string f = path + ": cameras[" + std::to_string(i) + "].";
			if (!n.isMap())
				return fail(error, f.substr(0, f.size() - 1) + ": expected a map", "rig: camera");
			CameraCalibration c;
			if (!n["name"].isString())
				return fail(error, f + "name: expected a string", "rig: camera name");
			c.name = static_cast<std::string>(n["name"]);
			double w = 0, h = 0;
			if (!readNumber(n["image_width"], w) || !readNumber(n["image_height"], h))
				return fail(error, f + "image_width/image_height: expected integers",
					    "rig: image size");
			// Real numbers are accepted (some tools write 640.) but must be
			// whole and in range before the cast (1e30 would be UB).
			if (!(w >= 1 && w <= Rig::kMaxImageSide && w == std::floor(w) && h >= 1 &&
			      h <= Rig::kMaxImageSide && h == std::floor(h)))
				return fail(error,
					    f + fmt("image_width/image_height: expected integers 1..%g, got %g x %g",
						    Rig::kMaxImageSide, w, h),
					    "rig: image size");
			c.imageWidth = static_cast<int>(w);
			c.imageHeight = static_cast<int>(h);
			if (!readMatrix(n["camera_matrix"], 3, 3, v, why))
				return fail(error, f + "camera_matrix: " + why, "rig: camera_matrix");
			c.cameraMatrix = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v);
			if (!readDistortion(n["distortion_coefficients"], c.distortion, why))
				return fail(error, f + "distortion_coefficients: " + why,
					    "rig: distortion_coefficients");
			bool rvec = false;
			if (!readRotation(n["R"], c.R, rvec, why))
				return fail(error, f + "R: " + why, "rig: R");
			if (rvec)
				PLOG(Camera, Info,
				     "%sR: a rotation vector, converted to a matrix as cv::Rodrigues does", f.c_str());
			if (!readMatrix(n["T"], 3, 1, v, why))
				return fail(error, f + "T: " + why + " (mm)", "rig: T");
			c.T = Eigen::Vector3d(v[0], v[1], v[2]);
			if (!n["view_check"].empty()) {
				double on = 1;
				if (!readNumber(n["view_check"], on) || !(on == 0 || on == 1))
					return fail(error, f + "view_check: expected 0 or 1", "rig: view_check");
				c.viewCheck = on != 0;
			}
			rig.cameras.push_back(std::move(c));
		}
	} catch (const std::exception &e) {
		return fail(error, path + ": parse error: " + exceptionText(e), "rig: parse error");
	}
	Status s = validateRig(rig, path, error);
	if (!s)
		return s;
	s = checkRigViews(rig, path, error);
	if (!s)
		return s;
	out = std::move(rig);
	return Status::ok();
}

Status saveRig(const std::string &path, const Rig &rig, std::string *error)
{
	Status s = validateRig(rig, path, error);
	if (!s)
		return s;
	// Keep the extension so FileStorage picks the format.
	const size_t dot = path.find_last_of('.');
	const size_t slash = path.find_last_of('/');
	const std::string ext = (dot != std::string::npos && (slash == std::string::npos || dot > slash))
					? path.substr(dot)
					: std::string(".yaml");
	const std::string tmp = path + ".tmp" + ext;
	try {
		cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
		if (!fs.isOpened())
			return fail(error, tmp + ": cannot create", "rig: cannot write");
		fs << "frame_rate" << rig.frameRateHz;
		if (!rig.viewCheck)
			fs << "view_check" << 0;
		fs << "volume_min" << toMat(rig.volume.minMm.data(), 3, 1);
		fs << "volume_max" << toMat(rig.volume.maxMm.data(), 3, 1);
		fs << "cameras"
		   << "[";
		for (const CameraCalibration &c : rig.cameras) {
			const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = c.cameraMatrix, R = c.R;
			fs << "{";
			fs << "name" << c.name;
			fs << "image_width" << c.imageWidth;
			fs << "image_height" << c.imageHeight;
			fs << "camera_matrix" << toMat(K.data(), 3, 3);
			fs << "distortion_coefficients" << toMat(c.distortion.data(), 1, 5);
			fs << "R" << toMat(R.data(), 3, 3);
			fs << "T" << toMat(c.T.data(), 3, 1);
			if (!c.viewCheck)
				fs << "view_check" << 0;
			fs << "}";
		}
		fs << "]";
		fs.release();
	} catch (const cv::Exception &e) {
		std::remove(tmp.c_str());
		return fail(error, tmp + ": write error: " + exceptionText(e), "rig: write error");
	}
	if (std::rename(tmp.c_str(), path.c_str()) != 0) {
		std::remove(tmp.c_str());
		return fail(error, path + ": cannot rename temporary file into place", "rig: rename");
	}
	return Status::ok();
}

CameraCalibration lookAtCamera(const std::string &name, const Eigen::Vector3d &eyeMm, const Eigen::Vector3d &targetMm,
			       int width, int height, double horizontalFovDeg)
{
	CameraCalibration c;
	c.name = name;
	c.imageWidth = width;
	c.imageHeight = height;
	const double f = 0.5 * width / std::tan(0.5 * horizontalFovDeg * M_PI / 180.0);
	c.cameraMatrix << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1;
	// Camera axes in world: z forward, x right, y down (world Y is up).
	const Eigen::Vector3d z = (targetMm - eyeMm).normalized();
	Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 1, 0));
	if (x.norm() < 1e-9)
		x = Eigen::Vector3d(1, 0, 0);
	x.normalize();
	const Eigen::Vector3d y = z.cross(x);
	c.R.row(0) = x.transpose();
	c.R.row(1) = y.transpose();
	c.R.row(2) = z.transpose();
	c.T = -c.R * eyeMm;
	return c;
}

} // namespace pirouette::common
