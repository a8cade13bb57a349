// SPDX-License-Identifier: Apache-2.0
#pragma once

// Reading one recording image (docs/recording-format.md) from a directory
// that may hold anything: the path is opened only as a regular file
// (O_NONBLOCK, so a FIFO or device cannot block the reader; fstat S_ISREG),
// the PNG header's declared size is checked against the camera's rig size
// before anything is decoded (a header claiming 100000 x 100000 never reaches
// the decoder), and a corrupt file ends as an error, never an abort.
//
// One decoder on every build (host, aarch64, armhf): libspng. PngReader is
// the replay camera's: its file buffer and the decoder's working memory (an
// arena handed to libspng and zlib) are allocated in init(), so reading and
// decoding an image of the configured size allocates nothing. readImage() is
// the convenience for host tools (allocates). For a cv::Mat (BGR) see
// image_file_cv.h (host builds).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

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

// An 8-bit image, rows packed (stride = width * channels): 1 channel grey or
// 3 channels RGB.
struct Image8 {
	std::vector<uint8_t> pixels;
	int width = 0, height = 0, channels = 0;
};

class PngReader
{
public:
	PngReader() = default;
	~PngReader();
	PngReader(const PngReader &) = delete;
	PngReader &operator=(const PngReader &) = delete;

	// Images of exactly width x height; preallocates everything.
	Status init(int width, int height);
	// Reads `path` (regular files only, header checked first) and decodes an
	// 8-bit PNG into dst (at least width * height * 3 bytes): grey PNGs
	// (colour types 0, 4) as 1 channel, all others as RGB (palette expanded,
	// alpha dropped), channels set accordingly. Allocation-free on success;
	// on failure *error (if given) says why, naming the file.
	Status read(const char *path, uint8_t *dst, size_t dstBytes, int &channels, std::string *error);
	// Decoder allocations that did not fit the preallocated arena (0 is the
	// design; they are served by malloc and still freed).
	uint64_t arenaFallbacks() const;

	struct Arena; // the decoder's working memory (image_file.cpp)

private:
	int width_ = 0, height_ = 0;
	std::vector<uint8_t> file_;
	Arena *arena_ = nullptr;
};

// Reads and decodes path as an 8-bit PNG of exactly width x height (see
// PngReader::read; out is grey or RGB). Allocates: host tools.
Status readImage(const std::string &path, int width, int height, Image8 &out, std::string *error);

// Grey (BT.601 weights, OpenCV's fixed-point rounding) from packed RGB.
void rgbToGrey(const uint8_t *rgb, uint8_t *grey, size_t pixels);

} // namespace pirouette::replay
