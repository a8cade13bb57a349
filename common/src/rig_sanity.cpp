// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/rig_sanity.h"

#include <cerrno>
#include <cstdio>

#include "pirouette/common/log.h"

namespace pirouette::common {

bool CameraView::ok() const
{
	return !inside && distanceMm <= kMaxCameraDistanceMm && total > 0 &&
	       visible >= kMinVisibleFraction * static_cast<double>(total);
}

CameraView viewOf(const CameraCalibration &cam, const CaptureVolume &volume)
{
	CameraView v;
	const Eigen::Vector3d c = cam.centreWorld();
	const Eigen::Vector3d mid = 0.5 * (volume.minMm + volume.maxMm);
	v.inside = (c.array() > volume.minMm.array()).all() && (c.array() < volume.maxMm.array()).all();
	v.distanceMm = (c - mid).norm();
	v.centreDepthMm = (cam.R * mid + cam.T).z();
	const Eigen::Vector3d step = (volume.maxMm - volume.minMm) / double(kViewGridSteps - 1);
	for (int i = 0; i < kViewGridSteps; ++i)
		for (int j = 0; j < kViewGridSteps; ++j)
			for (int k = 0; k < kViewGridSteps; ++k) {
				const Eigen::Vector3d p =
					volume.minMm + Eigen::Vector3d(i * step.x(), j * step.y(), k * step.z());
				Eigen::Vector2d px;
				++v.total;
				// In front by more than a millimetre (project() alone accepts any z > 0).
				if ((cam.R * p + cam.T).z() > 1.0 && cam.project(p, px) && px.x() >= -0.5 &&
				    px.y() >= -0.5 && px.x() < cam.imageWidth - 0.5 && px.y() < cam.imageHeight - 0.5)
					++v.visible;
			}
	return v;
}

namespace {

CameraCalibration inverted(const CameraCalibration &cam)
{
	CameraCalibration c = cam;
	c.R = cam.R.transpose();
	c.T = -cam.R.transpose() * cam.T;
	return c;
}

std::string describe(const CameraView &v)
{
	char buf[256];
	if (v.inside)
		snprintf(buf, sizeof(buf), "its centre lies inside the capture volume (%.0f mm from the volume centre)",
			 v.distanceMm);
	else if (v.distanceMm > kMaxCameraDistanceMm)
		snprintf(buf, sizeof(buf), "its centre is %.0f m from the volume centre (at most %.0f m expected)",
			 v.distanceMm / 1000.0, kMaxCameraDistanceMm / 1000.0);
	else
		snprintf(buf, sizeof(buf),
			 "it sees %d of %d sample points of the capture volume (at least %.0f%% expected; the volume "
			 "centre is %.0f mm %s the camera)",
			 v.visible, v.total, 100.0 * kMinVisibleFraction, std::abs(v.centreDepthMm),
			 v.centreDepthMm > 0 ? "in front of" : "behind");
	return buf;
}

} // namespace

Status checkRigViews(const Rig &rig, const std::string &source, std::string *error)
{
	if (!rig.viewCheck)
		return Status::ok();
	for (size_t i = 0; i < rig.cameras.size(); ++i) {
		const CameraCalibration &cam = rig.cameras[i];
		if (!cam.viewCheck)
			continue;
		const CameraView v = viewOf(cam, rig.volume);
		if (v.ok())
			continue;
		// Which common export mistake would explain it?
		CameraCalibration metres = cam;
		metres.T *= 1000.0;
		const CameraCalibration inv = inverted(cam);
		CameraCalibration invMetres = inv;
		invMetres.T *= 1000.0; // camera-to-world with its translation in metres
		// Every candidate that would pass is named (a camera looking along
		// a world axis at the volume can pass both as metres and inverted).
		std::string cause;
		auto add = [&](const std::string &c) {
			cause += (cause.empty() ? "" : "; or ") + c;
		};
		const Eigen::Vector3d c = cam.centreWorld();
		if (viewOf(metres, rig.volume).ok())
			add("T looks like metres (millimetres expected): T x 1000 puts the camera " +
			    std::to_string(static_cast<int>(std::lround(viewOf(metres, rig.volume).distanceMm))) +
			    " mm from the volume centre, looking at it");
		if (viewOf(inv, rig.volume).ok())
			add("R, T look like the camera-to-world pose (world-to-camera expected, X_cam = R X_world + T): "
			    "the inverse R' = R^T, T' = -R^T T looks at the volume");
		if (viewOf(invMetres, rig.volume).ok())
			add("R, T look like the camera-to-world pose with T in metres (world-to-camera in mm "
			    "expected): R' = R^T, T' = -1000 R^T T looks at the volume");
		if (cause.empty() && c.norm() < 100.0)
			add("the camera centre is within 0.1 m of the world origin: T may be in metres (millimetres "
			    "expected)");
		if (cause.empty())
			add("check R, T (world-to-camera, mm) and volume_min/volume_max (mm)");
		char where[128];
		snprintf(where, sizeof(where), " (camera centre %.0f %.0f %.0f mm)", c.x(), c.y(), c.z());
		const std::string msg = source + ": cameras[" + std::to_string(i) + "] '" + cam.name +
					"': does not view the capture volume: " + describe(v) + where +
					"; likely cause: " + cause +
					". For an unusual rig set view_check: 0 on the camera (or at the top level)";
		if (error)
			*error = msg;
		else
			PLOG(Camera, Error, "%s", msg.c_str());
		return Status::error(-EINVAL, "rig: camera view");
	}
	return Status::ok();
}

} // namespace pirouette::common
