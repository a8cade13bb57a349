// SPDX-License-Identifier: Apache-2.0
#pragma once

// A path as error messages show it: a relative path also names the directory
// it was resolved against ("rigs/a.yaml (relative to /home/box)"), so a
// message from a service or a script started elsewhere says where it looked.
// For error paths only (allocates).

#include <unistd.h>

#include <climits>
#include <string>

namespace pirouette::common {

inline std::string pathForMessage(const std::string &path)
{
	if (path.empty() || path[0] == '/')
		return path;
	char cwd[PATH_MAX];
	if (!::getcwd(cwd, sizeof(cwd)))
		return path + " (relative to the working directory)";
	return path + " (relative to " + cwd + ")";
}

} // namespace pirouette::common
