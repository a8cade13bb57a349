// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared by the file-parser fuzz targets: the parsers take a path, so each
// input is written to a file in a per-process temporary directory first.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

namespace pirouette::fuzz {

inline const std::string &workDir()
{
	static const std::string dir = [] {
		char tmpl[] = "/tmp/pirouette_fuzz_XXXXXX";
		if (!mkdtemp(tmpl))
			abort();
		return std::string(tmpl);
	}();
	return dir;
}

inline std::string writeInput(const std::string &name, const uint8_t *data, size_t size)
{
	const std::string path = workDir() + "/" + name;
	std::ofstream(path, std::ios::binary | std::ios::trunc)
		.write(reinterpret_cast<const char *>(data), std::streamsize(size));
	return path;
}

inline void writeText(const std::string &name, const std::string &text)
{
	std::ofstream(workDir() + "/" + name, std::ios::binary | std::ios::trunc) << text;
}

} // namespace pirouette::fuzz
