// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/image_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <exception>

#include <opencv2/imgcodecs.hpp>

namespace pirouette::replay {
namespace {

Status fail(std::string *error, const std::string &msg, int code = -EINVAL)
{
	if (error)
		*error = msg;
	return Status::error(code, "replay: bad image file");
}

uint32_t be32(const uint8_t *p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

} // namespace

bool parsePngHeader(const uint8_t *d, size_t n, PngInfo &out, std::string *error)
{
	static const uint8_t kSig[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };
	out = PngInfo{};
	if (n < 8 || memcmp(d, kSig, 8) != 0) {
		if (error)
			*error = "not a PNG file (no PNG signature)";
		return false;
	}
	if (n < 33 || be32(d + 8) != 13 || memcmp(d + 12, "IHDR", 4) != 0) {
		if (error)
			*error = "PNG without an IHDR chunk first";
		return false;
	}
	out.width = be32(d + 16);
	out.height = be32(d + 20);
	out.bitDepth = d[24];
	const int colourType = d[25];
	switch (colourType) {
	case 0:
		out.channels = 1;
		out.grey = true;
		break;
	case 2:
		out.channels = 3;
		break;
	case 3:
		out.channels = 1; // palette, decoded to colour
		break;
	case 4:
		out.channels = 2;
		out.grey = true;
		break;
	case 6:
		out.channels = 4;
		break;
	default:
		if (error)
			*error = "PNG colour type " + std::to_string(colourType) + " is not one of 0, 2, 3, 4, 6";
		return false;
	}
	return true;
}

Status readRegularFile(const std::string &path, size_t maxBytes, std::string &out, std::string *error)
{
	out.clear();
	// O_NONBLOCK: opening a FIFO without a writer returns at once instead of
	// waiting for one; fstat then refuses anything but a regular file.
	const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
	if (fd < 0)
		return fail(error, path + ": cannot open: " + strerror(errno), -errno);
	struct stat st;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		::close(fd);
		return fail(error, path + ": not a regular file (a FIFO, device or directory)");
	}
	if (uint64_t(st.st_size) > maxBytes) {
		::close(fd);
		return fail(error, path + ": " + std::to_string(st.st_size) + " bytes, more than the " +
					   std::to_string(maxBytes) + " expected at most");
	}
	out.resize(size_t(st.st_size));
	size_t got = 0;
	while (got < out.size()) {
		const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			break;
		got += size_t(r);
	}
	::close(fd);
	out.resize(got);
	return Status::ok();
}

Status probePng(const std::string &path, PngInfo &info, std::string *error)
{
	std::string head;
	// The header is in the first 33 bytes; read a little of any size file.
	const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
	if (fd < 0)
		return fail(error, path + ": cannot open: " + strerror(errno), -errno);
	struct stat st;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		::close(fd);
		return fail(error, path + ": not a regular file (a FIFO, device or directory)");
	}
	uint8_t buf[33];
	const ssize_t n = ::pread(fd, buf, sizeof(buf), 0);
	::close(fd);
	std::string why;
	if (n < 0 || !parsePngHeader(buf, size_t(n), info, &why))
		return fail(error, path + ": " + (n < 0 ? std::string("read failed") : why));
	return Status::ok();
}

Status readImage(const std::string &path, int width, int height, cv::Mat &out, std::string *error)
{
	out.release();
	// A PNG is at most its raw pixels (4 channels, 16 bit) plus chunk overhead.
	const size_t maxBytes = size_t(width) * size_t(height) * 8 + (1u << 20);
	std::string bytes;
	if (Status s = readRegularFile(path, maxBytes, bytes, error); !s)
		return s;
	PngInfo info;
	std::string why;
	if (!parsePngHeader(reinterpret_cast<const uint8_t *>(bytes.data()), bytes.size(), info, &why))
		return fail(error, path + ": " + why);
	if (info.width != uint32_t(width) || info.height != uint32_t(height))
		return fail(error, path + ": PNG header says " + std::to_string(info.width) + "x" +
					   std::to_string(info.height) + ", the rig's camera is " +
					   std::to_string(width) + "x" + std::to_string(height));
	if (info.bitDepth != 8)
		return fail(error, path + ": " + std::to_string(info.bitDepth) + "-bit PNG, expected 8-bit");
	try {
		const cv::Mat raw(1, int(bytes.size()), CV_8U, bytes.data());
		const int mode = info.channels == 1 && info.grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR;
		out = cv::imdecode(raw, mode);
	} catch (const std::exception &e) {
		out.release();
		return fail(error, path + ": cannot decode: " + e.what());
	}
	if (out.empty() || out.cols != width || out.rows != height || out.depth() != CV_8U ||
	    (out.channels() != 1 && out.channels() != 3)) {
		out.release();
		return fail(error, path + ": cannot decode (corrupt PNG data?)");
	}
	return Status::ok();
}

} // namespace pirouette::replay
