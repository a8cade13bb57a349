// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the 2-D keypoint file of `pirouette track2d --keypoints`
// (cli::parseKeypoints, outside input from external 2-D detectors).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "cli/track_keypoints.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const std::string text(reinterpret_cast<const char *>(data), size);
	pirouette::cli::KeypointFrames frames;
	std::string err;
	if (!pirouette::cli::parseKeypoints(text, "fuzz.csv", frames, err))
		return 0;
	for (const auto &[frame, kp] : frames)
		for (size_t j = 0; j < kp.first.size(); ++j)
			if (kp.second[j] && !(std::isfinite(kp.first[j][0]) && std::isfinite(kp.first[j][1])))
				abort(); // accepted a non-finite coordinate
	return 0;
}
