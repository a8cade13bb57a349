// SPDX-License-Identifier: Apache-2.0
#pragma once

// Reading one recording image (docs/recording-format.md) from a directory
// that may hold anything: the path is opened only as a regular file
// (O_NONBLOCK, so a FIFO or device cannot block the reader; fstat S_ISREG),
// the PNG header's declared size is checked against the camera's rig size
// before anything is decoded (a header claiming 100000 x 100000 never reaches
// the decoder), and decoder exceptions end as an error, not an abort.
// Host-side: allocates.

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "pirouette/common/status.h"

namespace pirouette::replay {

struct PngInfo {
	uint32_t width = 0, height = 0;
	int bitDepth = 0;
	int channels = 0;  // 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA, 1 palette
	bool grey = false; // colour type 0 or 4 (no colour information)
};

// Parses the PNG signature and IHDR chunk of the first bytes of a file.
// false (with *error naming what was expected) if they are not a PNG header.
bool parsePngHeader(const uint8_t *data, size_t size, PngInfo &out, std::string *error);

// Opens path as a regular file (never blocking) and reads at most maxBytes.
Status readRegularFile(const std::string &path, size_t maxBytes, std::string &out, std::string *error);

// Reads the PNG header of path (regular files only).
Status probePng(const std::string &path, PngInfo &out, std::string *error);

// Reads and decodes path as an 8-bit 1- or 3-channel PNG of exactly
// width x height (a 4-channel PNG is decoded as 3 channels). out is BGR or grey.
Status readImage(const std::string &path, int width, int height, cv::Mat &out, std::string *error);

} // namespace pirouette::replay
