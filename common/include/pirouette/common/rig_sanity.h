// SPDX-License-Identifier: Apache-2.0
#pragma once

// Geometric sanity of a rig calibration: does every camera look at the
// capture volume from a plausible place? Catches the two mistakes a
// calibration exported from another tool makes most often and that the
// per-field checks of validateRig() cannot see, because every number is in
// range:
//
//  - T in metres where millimetres are expected (the camera then sits a few
//    millimetres from the world origin, inside the capture volume);
//  - the camera-to-world pose where world-to-camera is expected (R, T
//    inverted: the camera looks away from the volume).
//
// A camera passes when (1) its centre is outside the capture volume, (2) it
// is at most kMaxCameraDistanceMm from the volume centre, and (3) at least
// kMinVisibleFraction of a 5 x 5 x 5 grid over the volume is in front of it
// and inside its image. A camera that fails is reported with what was found
// and, when T x 1000 or the inverted pose (R' = R^T, T' = -R^T T) would pass,
// that likely cause.
//
// Override for unusual rigs (a camera inside the volume, one that watches a
// corner of it): `view_check: 0` in a camera's map skips that camera,
// `view_check: 0` at the top level of the rig file skips all.

#include <string>

#include "pirouette/common/rig.h"
#include "pirouette/common/status.h"

namespace pirouette::common {

constexpr double kMaxCameraDistanceMm = 50000.0; // camera centre to volume centre
constexpr double kMinVisibleFraction = 0.1;      // of the volume's sample grid, in front and in the image
constexpr int kViewGridSteps = 5;                // per axis, corners included

struct CameraView {
	bool inside = false;        // camera centre inside the capture volume
	double distanceMm = 0.0;    // camera centre to volume centre
	double centreDepthMm = 0.0; // volume centre along the optical axis (negative: behind)
	int visible = 0;            // grid points in front and in the image
	int total = 0;
	bool ok() const;
};

// What camera `cam` sees of `volume` (no allocation).
CameraView viewOf(const CameraCalibration &cam, const CaptureVolume &volume);

// Checks every camera whose view check is on (rig.viewCheck and the camera's
// viewCheck). `source` names the rig in messages. The message names the
// camera, what was found, the likely cause and the override.
Status checkRigViews(const Rig &rig, const std::string &source, std::string *error = nullptr);

} // namespace pirouette::common
