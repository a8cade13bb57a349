// SPDX-License-Identifier: Apache-2.0
#pragma once

// The 2-D joint file of `pirouette track2d --keypoints FILE`: CSV
// `frame,joint,u,v` (pixels; joint names as in groundtruth.csv; an optional
// header line starting with "frame"). Outside input: every bad line is
// refused with file:line and what was expected.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "pirouette/body/body_model.h"

namespace pirouette::cli {

using Keypoints = std::array<std::array<float, 2>, body::kNumEvalJoints>;
using Visible = std::array<bool, body::kNumEvalJoints>;
using KeypointFrames = std::map<uint64_t, std::pair<Keypoints, Visible>>;

// Parses the text of a keypoint file (`name` is used in messages).
bool parseKeypoints(const std::string &text, const std::string &name, KeypointFrames &out, std::string &err);
// Reads it from a regular file (a FIFO or device is refused, not waited on).
bool readKeypoints(const std::string &path, KeypointFrames &out, std::string &err);

} // namespace pirouette::cli
