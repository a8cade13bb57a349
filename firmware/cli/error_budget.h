// SPDX-License-Identifier: Apache-2.0
#pragma once

// The error budget of a tracked recording (`pirouette track --budget`, the
// accuracy suite): which part of the error comes from where.
//   evidence floor: the blob fit started from the TRUE pose (the rendered
//     subject's body), fitted blob centres vs the true ones, mm
//     (`pirouette bench evidence`, yaw 0);
//   model floor: the best the latent space can reach -- per frame the
//     least-squares latent point x* = argmin |theta_GP(x) - theta_true|^2 of
//     the true joint angles through the GP mean, posed at the true root on
//     the tracker's body; mean 15-joint error against the truth, mm;
//   filter error: the tracked estimate (TrackRunResult::meanErrorMm);
//   heading error: TrackRunResult::headingMeanDeg.

#include <string>

#include "roots/trackers.h"

namespace pirouette::cli {

bool evidenceFloorMm(const std::string &recording, double &mm, std::string *error);

// The latent model and body of `bundle` (built from the model image) on the
// recording's groundtruth.bvh and groundtruth.csv.
bool modelFloorMm(const std::string &recording, const firmware::TrackerBundle &bundle, double &mm, std::string *error);

} // namespace pirouette::cli
