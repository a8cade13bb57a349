// SPDX-License-Identifier: Apache-2.0
#include "text.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace pirouette::mocap {

static std::string locate(const std::string &file, int line, const std::string &what)
{
	std::string s = file;
	if (line > 0) {
		s.append(":");
		s.append(std::to_string(line));
	}
	s.append(": ");
	s.append(what);
	return s;
}

ParseError::ParseError(const std::string &file, int line, const std::string &what)
	: std::runtime_error(locate(file, line, what)), file_(file), line_(line)
{
}

namespace detail {

static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

std::vector<Line> splitLines(const std::string &text)
{
	std::vector<Line> lines;
	const char *p = text.data();
	const char *end = p + text.size();
	int number = 1;
	Line cur;
	cur.number = 1;
	while (p < end) {
		const char c = *p;
		if (c == '\n' || c == '\r') {
			if (!cur.tokens.empty())
				lines.push_back(std::move(cur));
			cur = Line{};
			if (c == '\r' && p + 1 < end && p[1] == '\n')
				++p;
			++p;
			cur.number = ++number;
			continue;
		}
		if (isSpace(c) || c == '\0') {
			++p;
			continue;
		}
		const char *s = p;
		while (p < end && !isSpace(*p) && *p != '\n' && *p != '\r' && *p != '\0')
			++p;
		cur.tokens.emplace_back(s, size_t(p - s));
	}
	if (!cur.tokens.empty())
		lines.push_back(std::move(cur));
	return lines;
}

void fail(const std::string &file, int line, const std::string &what) { throw ParseError(file, line, what); }

static std::string quoted(std::string_view tok)
{
	std::string s(tok.substr(0, 40));
	for (char &c : s)
		if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f)
			c = '?';
	return "'" + s + (tok.size() > 40 ? "...'" : "'");
}

double parseNumber(std::string_view tok, const std::string &file, int line, const char *what)
{
	const char *b = tok.data();
	const char *e = b + tok.size();
	if (b < e && *b == '+')
		++b;
	double v = 0;
	auto [ptr, ec] = std::from_chars(b, e, v);
	if (ec != std::errc() || ptr != e || b == e)
		fail(file, line, std::string("expected a number for ") + what + ", got " + quoted(tok));
	if (!std::isfinite(v) || std::fabs(v) > 1e9)
		fail(file, line, std::string("number out of range for ") + what + ": " + quoted(tok));
	return v;
}

long parseCount(std::string_view tok, const std::string &file, int line, const char *what, long maxValue)
{
	long v = 0;
	auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
	if (ec == std::errc::result_out_of_range ||
	    (ec == std::errc() && ptr == tok.data() + tok.size() && v > maxValue))
		fail(file, line,
		     std::string(what) + " " + quoted(tok) + " exceeds the limit of " + std::to_string(maxValue));
	if (ec != std::errc() || ptr != tok.data() + tok.size() || v < 0)
		fail(file, line, std::string("expected a non-negative integer for ") + what + ", got " + quoted(tok));
	return v;
}

bool iequals(std::string_view a, std::string_view b)
{
	if (a.size() != b.size())
		return false;
	for (size_t i = 0; i < a.size(); ++i) {
		char x = a[i], y = b[i];
		if (x >= 'A' && x <= 'Z')
			x = char(x - 'A' + 'a');
		if (y >= 'A' && y <= 'Z')
			y = char(y - 'A' + 'a');
		if (x != y)
			return false;
	}
	return true;
}

std::string readFile(const std::string &path)
{
	std::ifstream in(path, std::ios::binary);
	if (!in)
		fail(path, 0, "cannot open file");
	std::ostringstream ss;
	ss << in.rdbuf();
	if (in.bad())
		fail(path, 0, "read error");
	return ss.str();
}

Eigen::Quaterniond axisQuat(int axis, double deg)
{
	return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::Unit(axis)));
}

} // namespace detail
} // namespace pirouette::mocap
