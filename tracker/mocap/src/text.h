// SPDX-License-Identifier: Apache-2.0
#pragma once

// Line/token splitting shared by the BVH and ASF/AMC readers. Accepts LF,
// CRLF and lone CR; spaces, tabs, \v, \f separate tokens. Every token keeps
// its 1-based line number for "file:line: expected ..." errors.

#include <string>
#include <string_view>
#include <vector>

#include "pirouette/mocap/mocap.h"

namespace pirouette::mocap::detail {

struct Line {
	int number = 0; // 1-based
	std::vector<std::string_view> tokens;
};

// Splits into non-empty lines (blank lines are dropped). Views point into text.
std::vector<Line> splitLines(const std::string &text);

[[noreturn]] void fail(const std::string &file, int line, const std::string &what);

// A finite number with |v| <= 1e9; otherwise ParseError naming `what`.
double parseNumber(std::string_view tok, const std::string &file, int line, const char *what);
// A non-negative integer <= maxValue.
long parseCount(std::string_view tok, const std::string &file, int line, const char *what, long maxValue);

bool iequals(std::string_view a, std::string_view b);
std::string readFile(const std::string &path); // ParseError(path, 0, ...) if unreadable

// Rotation about a principal axis, degrees.
Eigen::Quaterniond axisQuat(int axis, double deg);

} // namespace pirouette::mocap::detail
