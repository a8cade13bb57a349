// SPDX-License-Identifier: Apache-2.0
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "pirouette/common/log.h"
#include "pirouette/replay/replay.h"

namespace pirouette::replay {
namespace {

Status fail(std::string *error, const std::string &msg)
{
	if (error) // the caller reports it (once)
		*error = msg;
	else
		PLOG(Camera, Error, "%s", msg.c_str());
	return Status::error(-EINVAL, "replay: bad recording");
}

std::vector<std::string> splitCsv(const std::string &line)
{
	std::vector<std::string> out;
	std::string cur;
	for (char c : line) {
		if (c == ',') {
			out.push_back(cur);
			cur.clear();
		} else if (c != '\r') {
			cur.push_back(c);
		}
	}
	out.push_back(cur);
	return out;
}

// An integer that fits int64 (strtoll clamps an overflow to INT64_MAX and
// sets ERANGE: refused, not clamped).
bool parseInt(const std::string &s, int64_t &v)
{
	if (s.empty())
		return false;
	char *end = nullptr;
	errno = 0;
	v = std::strtoll(s.c_str(), &end, 10);
	return end && *end == 0 && errno != ERANGE;
}

// A finite number (strtod also reads "nan" and "inf").
bool parseDouble(const std::string &s, double &v)
{
	if (s.empty())
		return false;
	char *end = nullptr;
	errno = 0;
	v = std::strtod(s.c_str(), &end);
	return end && *end == 0 && errno != ERANGE && std::isfinite(v);
}

// Timestamps are ns since the recording clock's epoch, never negative
// (docs/recording-format.md), and below 2^62 ns (146 years) so mapping them
// onto a replay clock cannot overflow.
constexpr int64_t kMaxTimestampNs = int64_t(1) << 62;
// Ground-truth coordinates: within 1 km of the origin.
constexpr double kMaxGroundTruthMm = 1e6;

} // namespace

Status Recording::open(const std::string &dir, std::string *error)
{
	dir_ = dir;
	rows_.clear();
	Status s = common::loadRig(dir + "/rig.yaml", rig_, error);
	if (!s)
		return s;
	const std::string path = dir + "/frames.csv";
	std::ifstream in(path);
	if (!in)
		return fail(error, path + ": cannot open");
	std::string line;
	if (!std::getline(in, line))
		return fail(error, path + ":1: expected the header line");
	const std::vector<std::string> header = splitCsv(line);
	const size_t n = static_cast<size_t>(rig_.cameraCount());
	std::vector<std::string> expect = { "frame", "trigger_seq", "trigger_ns", "background" };
	for (size_t i = 0; i < n; ++i) {
		const std::string c = "cam" + std::to_string(i);
		expect.push_back(c + "_ns");
		expect.push_back(c + "_dropped");
		expect.push_back(c + "_flags");
	}
	if (header != expect)
		return fail(
			error, path + ":1: expected header '" +
				       [&] {
					       std::string h;
					       for (size_t i = 0; i < expect.size(); ++i)
						       h += (i ? "," : "") + expect[i];
					       return h;
				       }() +
				       "' (" + std::to_string(n) + " cameras in rig.yaml)");
	int lineNo = 1;
	while (std::getline(in, line)) {
		++lineNo;
		if (line.empty() || line == "\r")
			continue;
		const std::vector<std::string> f = splitCsv(line);
		const std::string where = path + ":" + std::to_string(lineNo) + ": ";
		if (f.size() != expect.size())
			return fail(error, where + "expected " + std::to_string(expect.size()) + " columns, got " +
						   std::to_string(f.size()));
		RecordingRow r;
		int64_t v;
		if (!parseInt(f[0], v) || v != static_cast<int64_t>(rows_.size()))
			return fail(error,
				    where + "frame: expected " + std::to_string(rows_.size()) + " (contiguous from 0)");
		r.frame = static_cast<uint64_t>(v);
		if (!parseInt(f[1], v) || v < 0 ||
		    (!rows_.empty() && static_cast<uint64_t>(v) <= rows_.back().triggerSeq))
			return fail(error, where + "trigger_seq: expected an increasing non-negative integer");
		r.triggerSeq = static_cast<uint64_t>(v);
		if (!parseInt(f[2], r.triggerNs) || r.triggerNs < 0 || r.triggerNs >= kMaxTimestampNs)
			return fail(error,
				    where + "trigger_ns: expected an integer in [0, 2^62) ns, got '" + f[2] + "'");
		if (!rows_.empty() && r.triggerNs <= rows_.back().triggerNs)
			return fail(error, where + "trigger_ns: " + f[2] + " is not after the previous row's " +
						   std::to_string(rows_.back().triggerNs) +
						   " (expected increasing times)");
		if (!parseInt(f[3], v) || (v != 0 && v != 1))
			return fail(error, where + "background: expected 0 or 1");
		r.background = v == 1;
		for (size_t i = 0; i < n; ++i) {
			const std::string c = "cam" + std::to_string(i);
			if (!parseInt(f[5 + 3 * i], v) || (v != 0 && v != 1))
				return fail(error, where + c + "_dropped: expected 0 or 1");
			r.dropped[i] = static_cast<uint8_t>(v);
			const bool okNs =
				parseInt(f[4 + 3 * i], r.camNs[i]) &&
				(r.dropped[i] ? r.camNs[i] == -1 : r.camNs[i] >= 0 && r.camNs[i] < kMaxTimestampNs);
			if (!okNs)
				return fail(error,
					    where + c + "_ns: expected " +
						    (r.dropped[i] ? std::string("-1 (the camera dropped the frame)")
								  : std::string("an integer in [0, 2^62) ns")) +
						    ", got '" + f[4 + 3 * i] + "'");
			if (!parseInt(f[6 + 3 * i], v) || v < 0)
				return fail(error, where + c + "_flags: expected a non-negative integer");
			r.flags[i] = static_cast<uint32_t>(v);
		}
		rows_.push_back(r);
	}
	PLOG(Camera, Info, "replay: %s: %zu frames, %zu cameras", dir.c_str(), rows_.size(), n);
	return Status::ok();
}

int Recording::backgroundFrames() const
{
	int n = 0;
	for (const RecordingRow &r : rows_)
		n += r.background;
	return n;
}

std::string Recording::imagePath(int camera, uint64_t frame) const
{
	char buf[64];
	snprintf(buf, sizeof(buf), "/cam%d/%06llu.png", camera, static_cast<unsigned long long>(frame));
	return dir_ + buf;
}

bool Recording::imagePath(int camera, uint64_t frame, char *buf, size_t size) const
{
	const int n = snprintf(buf, size, "%s/cam%d/%06llu.png", dir_.c_str(), camera,
			       static_cast<unsigned long long>(frame));
	return n > 0 && size_t(n) < size;
}

std::string Recording::maskPath(int camera, uint64_t frame) const
{
	char buf[64];
	snprintf(buf, sizeof(buf), "/mask%d/%06llu.png", camera, static_cast<unsigned long long>(frame));
	return dir_ + buf;
}

Status Recording::loadGroundTruth(const std::array<const char *, 15> &jointNames, std::vector<GroundTruthFrame> &out,
				  std::string *error) const
{
	out.clear();
	const std::string path = dir_ + "/groundtruth.csv";
	std::ifstream in(path);
	if (!in)
		return fail(error, path + ": cannot open");
	std::string line;
	if (!std::getline(in, line) || splitCsv(line) != std::vector<std::string>{ "frame", "joint", "x", "y", "z" })
		return fail(error, path + ":1: expected header 'frame,joint,x,y,z'");
	int lineNo = 1;
	while (std::getline(in, line)) {
		++lineNo;
		if (line.empty())
			continue;
		const std::vector<std::string> f = splitCsv(line);
		const std::string where = path + ":" + std::to_string(lineNo) + ": ";
		int64_t frame;
		if (f.size() != 5 || !parseInt(f[0], frame) || frame < 0)
			return fail(error, where + "expected frame,joint,x,y,z with an integer frame");
		int j = -1;
		for (int k = 0; k < 15; ++k)
			if (f[1] == jointNames[static_cast<size_t>(k)])
				j = k;
		if (j < 0)
			return fail(error, where + "joint: unknown name '" + f[1] + "'");
		double xyz[3];
		for (int k = 0; k < 3; ++k)
			if (!parseDouble(f[2 + static_cast<size_t>(k)], xyz[k]) || std::abs(xyz[k]) > kMaxGroundTruthMm)
				return fail(error, where + "x/y/z: expected finite numbers within +-1e6 mm");
		if (out.empty() || out.back().frame != static_cast<uint64_t>(frame)) {
			if (!out.empty() && out.back().frame > static_cast<uint64_t>(frame))
				return fail(error, where + "frame: expected non-decreasing frames");
			out.emplace_back();
			out.back().frame = static_cast<uint64_t>(frame);
		}
		for (int k = 0; k < 3; ++k)
			out.back().jointsMm[static_cast<size_t>(j)][static_cast<size_t>(k)] = xyz[k];
		if (out.back().present[static_cast<size_t>(j)])
			return fail(error, where + "joint: '" + f[1] + "' appears twice in frame " + f[0]);
		out.back().present[static_cast<size_t>(j)] = true;
	}
	return Status::ok();
}

} // namespace pirouette::replay
