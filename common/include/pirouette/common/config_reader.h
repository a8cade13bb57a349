// SPDX-License-Identifier: Apache-2.0
#pragma once

// The one reader of the project's YAML files (firmware config, training
// config, rig, sim config). It reads the file itself, checks the text
// (checkConfigText) before OpenCV's parser sees it, parses it from memory
// with cv::FileStorage, and turns every problem into one message
// "file:line: field: what was expected" (line of the field's key where the
// text has it). Off the hot path: allocates; no exceptions unless asked for
// (throwWith).

#include <cstddef>
#include <initializer_list>
#include <string>

#include <opencv2/core.hpp>

namespace pirouette::common {

// The largest config file read: the project's configs are a few kB.
inline constexpr size_t kMaxConfigBytes = size_t(1) << 20;

// A bounded, linear-time check of a YAML document before cv::FileStorage
// parses it, to the subset every config of the project is written in. It
// keeps OpenCV's parser off inputs it handles badly (a scalar after "---" on
// the same line loops forever in OpenCV 4.6; see docs/decisions.md): at most
// kMaxConfigBytes; UTF-8 text without NUL or control characters other than
// tab, CR, LF; a directive only as the first line (%YAML:1.x or %YAML 1.x);
// "---" and "..." alone on their line; the first content line a key at
// column 0 ("name:" then a space or the end of the line), i.e. the document
// is a block mapping; flow brackets nested at most 32 deep. Returns "" when
// the text passes, else what is wrong, with *line (1-based) where it is.
std::string checkConfigText(const std::string &text, int *line);

class ConfigReader
{
public:
	// Reads `path` (a regular file of at most kMaxConfigBytes), checks it
	// and parses it. false with error() set on failure; `what` names the
	// kind of file in the message ("firmware config", "rig", ...).
	bool open(const std::string &path, const char *what);
	const cv::FileNode &root() const { return root_; }
	const std::string &file() const { return file_; }
	bool failed() const { return !error_.empty(); }
	const std::string &error() const { return error_; }

	// Records the first error: "file:line: field: what" (without ":line"
	// when the field's key is not in the text, e.g. a missing field).
	// With throwWith set, calls it with the message instead of returning.
	void fail(const std::string &field, const std::string &what);
	using Thrower = void (*)(const std::string &message);
	void throwWith(Thrower t) { thrower_ = t; }
	// Line of a field ("outputs.osc.port", "cameras[1].name") in the text, 0
	// when not found.
	int lineOf(const std::string &field) const;

	// Fields by parent and key; prefix + key names the field in messages.
	// Absent (or null) fields leave `out` as it is.
	void str(const cv::FileNode &parent, const char *key, const std::string &prefix, std::string &out);
	bool number(const cv::FileNode &parent, const char *key, const std::string &prefix, double &out);
	template<typename T>
	void integer(const cv::FileNode &parent, const char *key, const std::string &prefix, T &out, double lo,
		     double hi)
	{
		double v = 0;
		if (number(parent, key, prefix, v) && checkInteger(prefix + key, v, lo, hi))
			out = T(v);
	}
	void flag(const cv::FileNode &parent, const char *key, const std::string &prefix, bool &out);
	// One of `names` (index into it); `current` when absent or wrong.
	int choice(const cv::FileNode &parent, const char *key, const std::string &prefix,
		   std::initializer_list<const char *> names, int current);
	// Unknown keys are errors: a typo must not silently fall back to a
	// default. An absent node passes; a present one that is not a map fails.
	void known(const cv::FileNode &n, const std::string &prefix, std::initializer_list<const char *> keys);
	// A section of root: a map, or absent (empty node) -- never a scalar.
	cv::FileNode section(const cv::FileNode &root, const char *key);

	// Fields by node; `field` names it in messages; `def` when absent.
	double real(const cv::FileNode &n, const std::string &field, double def, double lo, double hi);
	int integer(const cv::FileNode &n, const std::string &field, int def, int lo, int hi);
	// A non-empty, increasing list of numbers in [lo, hi].
	std::vector<double> reals(const cv::FileNode &n, const std::string &field, const std::vector<double> &def,
				  double lo, double hi);
	std::string string(const cv::FileNode &n, const std::string &field, const std::string &def, bool required);

private:
	bool checkInteger(const std::string &field, double v, double lo, double hi);

	std::string file_, text_, error_;
	cv::FileStorage fs_;
	cv::FileNode root_;
	Thrower thrower_ = nullptr;
};

} // namespace pirouette::common
