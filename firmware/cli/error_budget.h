// SPDX-License-Identifier: Apache-2.0
#pragma once

// The error budget of a tracked recording (`pirouette track --budget`, the
// accuracy suite): which part of the error comes from where.
//   evidence floor: the blob fit started from the TRUE pose (the rendered
//     subject's body), fitted blob centres vs the true ones, mm
//     (`pirouette bench evidence`, yaw 0);
//   model floor: the best the latent space can reach -- per frame the
//     latent point and root whose pose on the tracker's body is nearest the
//     true 15 joints (least squares over x and the 6 root unknowns, started
//     from x* = argmin |theta_GP(x) - theta_true|^2 at the true root); mean
//     15-joint error against the truth, mm. The root is free because the
//     tracker estimates it: at the true root a subject whose mocap tilts the
//     pelvis differently from the training subject's (CMU 14 against 13:
//     10 degrees of pitch) costs 50 mm that no tracker pays
//     (docs/decisions.md "The model floor frees the root");
//   filter error: the tracked estimate (TrackRunResult::meanErrorMm);
//   heading error: TrackRunResult::headingMeanDeg.

#include <array>
#include <string>

#include <Eigen/Core>

#include "roots/trackers.h"

namespace pirouette::cli {

bool evidenceFloorMm(const std::string &recording, double &mm, std::string *error);

// The latent model and body of `bundle` (built from the model image) on the
// recording's groundtruth.bvh and groundtruth.csv.
bool modelFloorMm(const std::string &recording, const firmware::TrackerBundle &bundle, double &mm, std::string *error);

// The model floor taken apart (`pirouette bench floor`): the same frames,
// joint angles either the latent optimum x* (as the model floor) or the true
// ones, posed at the true root on one of these bodies:
//   tracker -- bundle.body, the training subject's (latent: the model floor);
//   truth   -- the rendered subject's own (groundtruth.bvh retargeted);
//   given   -- `given` when not null (e.g. a calibrated body).
// latent/truth is what the latent space alone costs, true/tracker what the
// body alone costs, true/truth the retargeting residual (the model's 19 DOF
// and rigid hands and feet against the mocap skeleton).
struct FloorRow {
	double meanMm = -1.0;                               // mean 15-joint error; < 0: not computed
	std::array<double, body::kNumEvalJoints> jointMm{}; // per joint, body::kEvalJointNames order
};
// joint*: the latent point nearest the truth in the 15 joints' positions on
// that body (least squares, started from x* and the previous frame's), at
// the true root; free*: the root free too (6 more unknowns), what a tracker
// that estimates the root can reach at best (modelFloorMm: freeTracker).
struct ModelFloorBreakdown {
	FloorRow latentTracker, latentTruth, latentGiven;
	FloorRow jointTracker, jointTruth, jointGiven;
	FloorRow freeTracker, freeTruth, freeGiven; // joint space, root free
	FloorRow trueTracker, trueTruth, trueGiven;
	double thetaRmsRad = 0.0; // rms over frames and DOFs of theta_GP(x*) - theta_true
	// The free root's move from the true root (freeTracker): mean
	// position shift (mm) and mean rotation in the pelvis frame (rotation
	// vector, rad; a systematic tilt shows as a large mean), and the mean angle.
	Eigen::Vector3d rootShiftMm = Eigen::Vector3d::Zero();
	Eigen::Vector3d rootTiltRad = Eigen::Vector3d::Zero();
	double rootAngleRad = 0.0;
	int frames = 0;
};
bool modelFloorBreakdown(const std::string &recording, const firmware::TrackerBundle &bundle,
			 const body::BodyModelF *given, ModelFloorBreakdown &out, std::string *error);

} // namespace pirouette::cli
