// SPDX-License-Identifier: Apache-2.0
#include "cli/track_keypoints.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "pirouette/replay/image_file.h"

namespace pirouette::cli {

namespace {

// Pixel coordinates beyond this are no detection (and overflow float maths).
constexpr float kMaxPixel = 1e6f;

bool allDigits(const std::string &s)
{
	if (s.empty() || s.size() > 19)
		return false;
	for (char c : s)
		if (c < '0' || c > '9')
			return false;
	return true;
}

} // namespace

bool parseKeypoints(const std::string &text, const std::string &name, KeypointFrames &out, std::string &err)
{
	std::istringstream f(text);
	std::string line;
	int n = 0;
	while (std::getline(f, line)) {
		++n;
		if (!line.empty() && line.back() == '\r')
			line.pop_back();
		if (line.empty() || (n == 1 && line.rfind("frame", 0) == 0))
			continue;
		std::stringstream ss(line);
		std::string fr, joint, u, v;
		if (!std::getline(ss, fr, ',') || !std::getline(ss, joint, ',') || !std::getline(ss, u, ',') ||
		    !std::getline(ss, v)) {
			err = name + ":" + std::to_string(n) + ": expected `frame,joint,u,v`";
			return false;
		}
		const int j = body::evalJointIndex(joint.c_str());
		char *e2 = nullptr, *e3 = nullptr;
		const float pu = strtof(u.c_str(), &e2), pv = strtof(v.c_str(), &e3);
		if (j < 0 || !allDigits(fr) || u.empty() || v.empty() || *e2 || *e3 || !std::isfinite(pu) ||
		    !std::isfinite(pv) || std::fabs(pu) > kMaxPixel || std::fabs(pv) > kMaxPixel) {
			err = name + ":" + std::to_string(n) +
			      ": expected a frame number, one of the 15 joint names "
			      "(groundtruth.csv) and two finite pixel coordinates";
			return false;
		}
		auto &slot = out[strtoull(fr.c_str(), nullptr, 10)];
		slot.first[size_t(j)] = { pu, pv };
		slot.second[size_t(j)] = true;
	}
	return true;
}

bool readKeypoints(const std::string &path, KeypointFrames &out, std::string &err)
{
	std::string text;
	if (!replay::readRegularFile(path, size_t(1) << 30, text, &err))
		return false;
	return parseKeypoints(text, path, out, err);
}

} // namespace pirouette::cli
