// SPDX-License-Identifier: Apache-2.0
#pragma once

// Host tools: a recording image as a cv::Mat (BGR, or grey for a grey PNG),
// decoded by the same libspng reader as the replay cameras (image_file.h).
// Needs OpenCV imgproc (the host's OpenCV::host).

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "pirouette/replay/image_file.h"

namespace pirouette::replay {

inline Status readImage(const std::string &path, int width, int height, cv::Mat &out, std::string *error)
{
	out.release();
	Image8 img;
	if (Status s = readImage(path, width, height, img, error); !s)
		return s;
	const cv::Mat wrapped(img.height, img.width, img.channels == 1 ? CV_8UC1 : CV_8UC3, img.pixels.data());
	if (img.channels == 1)
		out = wrapped.clone();
	else
		cv::cvtColor(wrapped, out, cv::COLOR_RGB2BGR);
	return Status::ok();
}

} // namespace pirouette::replay
