// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/config_reader.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "pirouette/common/cv_error.h"
#include "pirouette/common/path_message.h"

namespace pirouette::common {

namespace {

// Length of the UTF-8 sequence at s[i] (1..4), 0 when it is not valid.
size_t utf8Length(const std::string &s, size_t i)
{
	const auto b = [&](size_t k) {
		return static_cast<unsigned char>(s[k]);
	};
	const unsigned char c = b(i);
	if (c < 0x80)
		return 1;
	size_t n = c >= 0xF0 && c <= 0xF4 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 && c <= 0xDF ? 2 : 0;
	if (n == 0 || i + n > s.size())
		return 0;
	for (size_t k = 1; k < n; ++k)
		if ((b(i + k) & 0xC0) != 0x80)
			return 0;
	return n;
}

bool keyChar(char c)
{
	return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
	       c == '.';
}

// The line as written without a trailing CR.
std::string lineAt(const std::string &text, size_t begin, size_t end)
{
	if (end > begin && text[end - 1] == '\r')
		--end;
	return text.substr(begin, end - begin);
}

// Only spaces or a comment from `from` on.
bool restIsBlank(const std::string &l, size_t from)
{
	for (size_t i = from; i < l.size(); ++i) {
		if (l[i] == '#')
			return l[i - 1] == ' ' || l[i - 1] == '\t';
		if (l[i] != ' ' && l[i] != '\t')
			return false;
	}
	return true;
}

} // namespace

std::string checkConfigText(const std::string &text, int *line)
{
	*line = 0;
	if (text.size() > kMaxConfigBytes)
		return "larger than " + std::to_string(kMaxConfigBytes) + " bytes";
	int n = 1;
	for (size_t i = 0; i < text.size();) {
		const unsigned char c = static_cast<unsigned char>(text[i]);
		if (c == '\n')
			++n;
		if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) {
			*line = n;
			return "control character (byte " + std::to_string(c) + ") in the text";
		}
		const size_t len = utf8Length(text, i);
		if (len == 0) {
			*line = n;
			return "not UTF-8 text";
		}
		i += len;
	}
	bool content = false;
	int depth = 0;
	n = 0;
	for (size_t begin = 0; begin <= text.size();) {
		size_t end = text.find('\n', begin);
		if (end == std::string::npos)
			end = text.size();
		const std::string l = lineAt(text, begin, end);
		++n;
		begin = end + 1;
		size_t ind = l.find_first_not_of(" \t");
		if (ind == std::string::npos || l[ind] == '#') {
			if (end == text.size())
				break;
			continue;
		}
		*line = n;
		if (l[0] == '%') {
			if (n != 1 || (l.compare(0, 8, "%YAML:1.") != 0 && l.compare(0, 8, "%YAML 1.") != 0))
				return "a directive is allowed only as the first line (%YAML:1.0)";
		} else if (l.compare(0, 3, "---") == 0 || l.compare(0, 3, "...") == 0) {
			if (!restIsBlank(l, 3))
				return "'" + l.substr(0, 3) + "' must stand alone on its line";
			if (l[0] == '-' && content)
				return "one document only (a second '---')";
		} else if (!content) {
			size_t k = 0;
			if (l[0] == '"' || l[0] == '\'') {
				k = l.find(l[0], 1);
				k = k == std::string::npos ? 0 : k + 1;
			} else {
				while (k < l.size() && keyChar(l[k]))
					++k;
			}
			if (ind != 0 || k == 0 || k >= l.size() || l[k] != ':' ||
			    (k + 1 < l.size() && l[k + 1] != ' ' && l[k + 1] != '\t'))
				return "expected a mapping of fields: 'name: value' starting at column 0";
			content = true;
		}
		// Flow nesting (quotes and comments are not told apart: a bound, not a parser).
		for (char ch : l) {
			if (ch == '[' || ch == '{')
				++depth;
			else if ((ch == ']' || ch == '}') && depth > 0)
				--depth;
			if (depth > 32)
				return "brackets nested more than 32 deep";
		}
		if (end == text.size())
			break;
	}
	*line = 0;
	if (!content)
		return "no fields (expected a mapping of fields)";
	return "";
}

bool ConfigReader::open(const std::string &path, const char *what)
{
	file_ = path;
	error_.clear();
	struct stat st {
	};
	// A regular file only: a FIFO or a device would block or never end.
	if (::stat(path.c_str(), &st) != 0) {
		error_ = pathForMessage(path) + ": cannot open (no such file; expected a " + what + " YAML file)";
		return false;
	}
	if (!S_ISREG(st.st_mode)) {
		error_ = path + ": cannot open (not a regular file; expected a " + what + " YAML file)";
		return false;
	}
	if (size_t(st.st_size) > kMaxConfigBytes) {
		error_ = path + ": larger than " + std::to_string(kMaxConfigBytes) + " bytes (expected a " + what +
			 " YAML file)";
		return false;
	}
	std::ifstream in(path, std::ios::binary);
	std::ostringstream ss;
	ss << in.rdbuf();
	if (!in && !in.eof()) {
		error_ = path + ": cannot read";
		return false;
	}
	text_ = ss.str();
	int line = 0;
	const std::string why = checkConfigText(text_, &line);
	if (!why.empty()) {
		error_ = path + (line > 0 ? ":" + std::to_string(line) : "") + ": not a " + what + " YAML file: " + why;
		return false;
	}
	try {
		fs_.open(text_, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
	} catch (const std::exception &e) { // cv::Exception, or the parser's std::length_error / bad_alloc
		error_ = path + ": not valid YAML: " + exceptionText(e);
		return false;
	}
	if (!fs_.isOpened()) {
		error_ = path + ": cannot parse as YAML";
		return false;
	}
	root_ = fs_.root();
	return true;
}

void ConfigReader::fail(const std::string &field, const std::string &what)
{
	if (error_.empty()) {
		const int line = lineOf(field);
		error_ = file_ + (line > 0 ? ":" + std::to_string(line) : "") + ": " + field + ": " + what;
	}
	if (thrower_)
		thrower_(error_);
}

int ConfigReader::lineOf(const std::string &field) const
{
	// Walk the path through the block structure by indentation: each key is
	// looked for below its parent, deeper than it; [i] counts the parent's
	// "- " items. Flow collections ({ ... } on one line) end the walk at
	// the line that holds them.
	struct Line {
		int indent;
		std::string body;
	};
	std::vector<Line> lines;
	for (size_t b = 0; b <= text_.size();) {
		size_t e = text_.find('\n', b);
		if (e == std::string::npos)
			e = text_.size();
		const std::string l = lineAt(text_, b, e);
		const size_t ind = l.find_first_not_of(' ');
		lines.push_back(ind == std::string::npos || l[ind] == '#' ? Line{ -1, "" }
									  : Line{ int(ind), l.substr(ind) });
		b = e + 1;
		if (e == text_.size())
			break;
	}
	size_t at = 0;   // search from this line
	int parent = -1; // indentation of the parent
	int found = 0;
	size_t pos = 0;
	while (pos < field.size()) {
		size_t next = field.find_first_of(".[", pos);
		if (next == std::string::npos)
			next = field.size();
		const std::string key = field.substr(pos, next - pos);
		int index = -1;
		pos = next;
		if (pos < field.size() && field[pos] == '[') {
			const size_t close = field.find(']', pos);
			if (close == std::string::npos)
				return found;
			index = std::atoi(field.c_str() + pos + 1);
			pos = close + 1;
		}
		if (pos < field.size() && field[pos] == '.')
			++pos;
		bool ok = false;
		for (size_t i = at; i < lines.size(); ++i) {
			const Line &l = lines[i];
			if (l.indent < 0)
				continue;
			if (l.indent <= parent && i > at)
				break; // left the parent
			std::string body = l.body;
			if (body.compare(0, 2, "- ") == 0)
				body = body.substr(2);
			if (!key.empty() && body.compare(0, key.size() + 1, key + ":") == 0) {
				ok = true;
				found = int(i) + 1;
				at = i;
				parent = l.indent;
				break;
			}
			if (!key.empty() && body.find(key + ":") != std::string::npos &&
			    body.find('{') != std::string::npos) {
				return int(i) + 1; // in a flow map on this line
			}
		}
		if (!ok)
			return found;
		if (index >= 0) {
			int seen = -1;
			bool item = false;
			for (size_t i = at + 1; i < lines.size(); ++i) {
				const Line &l = lines[i];
				if (l.indent < 0)
					continue;
				if (l.indent <= parent && l.body.compare(0, 1, "-") != 0)
					break;
				if (l.body.compare(0, 1, "-") == 0 && ++seen == index) {
					found = int(i) + 1;
					at = i;
					parent = l.indent;
					item = true;
					break;
				}
			}
			if (!item)
				return found;
		}
	}
	return found;
}

void ConfigReader::str(const cv::FileNode &parent, const char *key, const std::string &prefix, std::string &out)
{
	const cv::FileNode n = parent[key];
	if (n.empty() || n.isNone())
		return;
	if (!n.isString()) {
		fail(prefix + key, "expected a string");
		return;
	}
	out = std::string(n);
}

bool ConfigReader::number(const cv::FileNode &parent, const char *key, const std::string &prefix, double &out)
{
	const cv::FileNode n = parent[key];
	if (n.empty() || n.isNone())
		return false;
	if (!n.isInt() && !n.isReal()) {
		fail(prefix + key, "expected a number");
		return false;
	}
	out = double(n);
	return true;
}

bool ConfigReader::checkInteger(const std::string &field, double v, double lo, double hi)
{
	if (v != std::floor(v) || v < lo || v > hi) {
		char b[96];
		snprintf(b, sizeof(b), "expected an integer in [%.0f, %.0f], got %g", lo, hi, v);
		fail(field, b);
		return false;
	}
	return true;
}

void ConfigReader::flag(const cv::FileNode &parent, const char *key, const std::string &prefix, bool &out)
{
	int v = out ? 1 : 0;
	integer(parent, key, prefix, v, 0, 1);
	out = v != 0;
}

int ConfigReader::choice(const cv::FileNode &parent, const char *key, const std::string &prefix,
			 std::initializer_list<const char *> names, int current)
{
	std::string s;
	str(parent, key, prefix, s);
	if (s.empty())
		return current;
	int i = 0;
	std::string list;
	for (const char *n : names) {
		if (s == n)
			return i;
		list += (i ? ", " : "") + std::string(n);
		++i;
	}
	fail(prefix + key, "expected one of " + list + ", got '" + s + "'");
	return current;
}

void ConfigReader::known(const cv::FileNode &n, const std::string &prefix, std::initializer_list<const char *> keys)
{
	if (n.empty() || n.isNone())
		return;
	if (!n.isMap()) {
		fail(prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1), "expected a map");
		return;
	}
	for (const std::string &k : n.keys()) {
		bool ok = false;
		std::string list;
		for (const char *w : keys) {
			ok = ok || k == w;
			list += (list.empty() ? "" : ", ") + std::string(w);
		}
		if (!ok)
			fail(prefix + k, "unknown field (expected one of " + list + ")");
	}
}

cv::FileNode ConfigReader::section(const cv::FileNode &root, const char *key)
{
	const cv::FileNode n = root[key];
	if (!n.empty() && !n.isNone() && !n.isMap()) {
		fail(key, "expected a map");
		return {}; // reading fields of a non-map would throw
	}
	return n;
}

double ConfigReader::real(const cv::FileNode &n, const std::string &field, double def, double lo, double hi)
{
	if (n.empty())
		return def;
	if (!n.isReal() && !n.isInt()) {
		fail(field, "expected a number");
		return def;
	}
	const double v = static_cast<double>(n);
	if (!(v >= lo && v <= hi)) {
		fail(field, "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
				    std::to_string(v));
		return def;
	}
	return v;
}

int ConfigReader::integer(const cv::FileNode &n, const std::string &field, int def, int lo, int hi)
{
	if (n.empty())
		return def;
	if (!n.isInt()) {
		fail(field, "expected an integer");
		return def;
	}
	const int v = static_cast<int>(n);
	if (v < lo || v > hi) {
		fail(field, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
				    std::to_string(v));
		return def;
	}
	return v;
}

std::vector<double> ConfigReader::reals(const cv::FileNode &n, const std::string &field, const std::vector<double> &def,
					double lo, double hi)
{
	if (n.empty())
		return def;
	if (!n.isSeq() || n.size() == 0) {
		fail(field, "expected a non-empty list of numbers");
		return def;
	}
	std::vector<double> v;
	for (size_t i = 0; i < n.size(); ++i)
		v.push_back(real(n[static_cast<int>(i)], field + "[" + std::to_string(i) + "]", 0, lo, hi));
	if (!std::is_sorted(v.begin(), v.end()))
		fail(field, "expected the values in increasing order");
	return v;
}

std::string ConfigReader::string(const cv::FileNode &n, const std::string &field, const std::string &def, bool required)
{
	if (n.empty()) {
		if (required)
			fail(field, "missing (required)");
		return def;
	}
	if (!n.isString()) {
		fail(field, "expected a string");
		return def;
	}
	return static_cast<std::string>(n);
}

} // namespace pirouette::common
