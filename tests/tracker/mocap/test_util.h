// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <fstream>
#include <sstream>
#include <string>

inline std::string dataPath(const std::string &name) { return std::string(PIROUETTE_TEST_DATA_DIR) + "/mocap/" + name; }

inline std::string readText(const std::string &path)
{
	std::ifstream in(path, std::ios::binary);
	std::ostringstream ss;
	ss << in.rdbuf();
	return ss.str();
}

// Sets the `length` of an ASF bone to 0 (the cgspeed BVH drop, data README).
inline std::string zeroBoneLength(std::string asf, const std::string &bone)
{
	const size_t at = asf.find("name " + bone);
	const size_t len = asf.find("length", at);
	const size_t eol = asf.find_first_of("\r\n", len);
	return asf.replace(len, eol - len, "length 0");
}
