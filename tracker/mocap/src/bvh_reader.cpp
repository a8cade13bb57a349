// SPDX-License-Identifier: Apache-2.0
// BVH reader: any channel order per joint, End Site, CRLF/LF, tabs; the
// MotionBuilder, 3ds Max and CMU-name variants differ only in names.

#include <cmath>

#include "text.h"

namespace pirouette::mocap {

using detail::fail;
using detail::iequals;
using detail::Line;

namespace {

struct BvhParser {
	const std::string &file;
	const LoadOptions &opt;
	const std::vector<Line> &lines;
	size_t li = 0; // current line
	size_t ti = 0; // current token within the line
	Clip &clip;
	int channelCount = 0;

	bool atEnd() const { return li >= lines.size(); }
	int lineNo() const
	{
		if (lines.empty())
			return 0;
		return atEnd() ? lines.back().number : lines[li].number;
	}
	std::string_view peek() const { return atEnd() ? std::string_view() : lines[li].tokens[ti]; }
	std::string_view next(const char *expected)
	{
		if (atEnd())
			fail(file, lineNo(), std::string("unexpected end of file, expected ") + expected);
		std::string_view t = lines[li].tokens[ti];
		if (++ti >= lines[li].tokens.size()) {
			++li;
			ti = 0;
		}
		return t;
	}
	// The rest of the current line (joint names may contain spaces).
	std::string restOfLine(const char *expected)
	{
		if (atEnd() || ti == 0)
			fail(file, lineNo(), std::string("expected ") + expected + " on the same line");
		std::string s;
		const Line &l = lines[li];
		// Stop before a '{' on the same line ("JOINT Hips {").
		for (; ti < l.tokens.size() && l.tokens[ti] != "{"; ++ti) {
			if (!s.empty())
				s += ' ';
			s += l.tokens[ti];
		}
		if (ti >= l.tokens.size()) {
			++li;
			ti = 0;
		}
		if (s.empty())
			fail(file, l.number, std::string("expected ") + expected);
		return s;
	}
	void expect(std::string_view word)
	{
		const int n = lineNo();
		std::string_view t = next(std::string(word).c_str());
		if (!iequals(t, word))
			fail(file, n,
			     "expected '" + std::string(word) + "', got '" + std::string(t.substr(0, 40)) + "'");
	}
	double number(const char *what)
	{
		const int n = lineNo();
		return detail::parseNumber(next(what), file, n, what);
	}

	int addJoint(const std::string &name, int parent, bool endSite)
	{
		if (int(clip.skeleton.joints.size()) >= opt.maxJoints)
			fail(file, lineNo(), "more than " + std::to_string(opt.maxJoints) + " joints");
		SkeletonJoint j;
		j.name = name;
		j.parent = parent;
		j.endSite = endSite;
		clip.skeleton.joints.push_back(std::move(j));
		return int(clip.skeleton.joints.size()) - 1;
	}

	// Parses "{ OFFSET .. CHANNELS .. children }" of joint `self`.
	void jointBody(int self, int depth)
	{
		if (depth > opt.maxJoints)
			fail(file, lineNo(), "hierarchy nested too deeply");
		expect("{");
		expect("OFFSET");
		Eigen::Vector3d off;
		for (int c = 0; c < 3; ++c)
			off[c] = number("OFFSET");
		clip.skeleton.joints[size_t(self)].offset = off;
		if (clip.skeleton.joints[size_t(self)].endSite) {
			expect("}");
			return;
		}
		if (iequals(peek(), "CHANNELS")) {
			next("CHANNELS");
			const int n = lineNo();
			const long count = detail::parseCount(next("channel count"), file, n, "channel count", 6);
			std::vector<Channel> ch;
			for (long c = 0; c < count; ++c) {
				const int ln = lineNo();
				std::string_view t = next("a channel name");
				static const char *names[] = { "Xposition", "Yposition", "Zposition",
							       "Xrotation", "Yrotation", "Zrotation" };
				int k = -1;
				for (int i = 0; i < 6; ++i)
					if (iequals(t, names[i]))
						k = i;
				if (k < 0)
					fail(file, ln,
					     "expected a channel name (Xposition..Zrotation), got '" +
						     std::string(t.substr(0, 40)) + "'");
				for (Channel e : ch)
					if (int(e) == k)
						fail(file, ln, "channel '" + std::string(t) + "' listed twice");
				ch.push_back(Channel(k));
			}
			channelCount += int(count);
			clip.skeleton.joints[size_t(self)].channels = std::move(ch);
		}
		for (;;) {
			const int ln = lineNo();
			std::string_view t = next("JOINT, End Site or '}'");
			if (t == "}")
				return;
			if (iequals(t, "JOINT")) {
				const std::string name = restOfLine("a joint name");
				jointBody(addJoint(name, self, false), depth + 1);
			} else if (iequals(t, "End")) {
				expect("Site");
				const std::string name = clip.skeleton.joints[size_t(self)].name + "_end";
				jointBody(addJoint(name, self, true), depth + 1);
			} else {
				fail(file, ln,
				     "expected JOINT, End Site or '}', got '" + std::string(t.substr(0, 40)) + "'");
			}
		}
	}
};

double guessUnitMm(const Skeleton &skel)
{
	// Rest positions.
	std::vector<Eigen::Vector3d> p(skel.joints.size());
	for (size_t i = 0; i < skel.joints.size(); ++i) {
		const auto &j = skel.joints[i];
		p[i] = j.parent >= 0 ? Eigen::Vector3d(p[size_t(j.parent)] + j.offset) : Eigen::Vector3d::Zero();
	}
	const auto map = mapEvalJoints(skel);
	double leg = 0;
	if (map[body::JLHip] >= 0 && map[body::JLKnee] >= 0 && map[body::JLAnkle] >= 0)
		leg = (p[size_t(map[body::JLHip])] - p[size_t(map[body::JLKnee])]).norm() +
		      (p[size_t(map[body::JLKnee])] - p[size_t(map[body::JLAnkle])]).norm();
	if (leg > 0) {
		// Hip to ankle of a person: 0.6..1.1 m.
		if (leg < 1.5)
			return 1000.0;
		if (leg < 25)
			return 25.4 / 0.45; // CMU / cgspeed units
		if (leg < 50)
			return 25.4;
		if (leg < 150)
			return 10.0;
		return 1.0;
	}
	double lo = 0, hi = 0;
	for (const auto &q : p) {
		lo = std::min(lo, q.y());
		hi = std::max(hi, q.y());
	}
	const double h = hi - lo;
	if (h < 3)
		return 1000.0;
	if (h < 50)
		return 25.4 / 0.45;
	if (h < 100)
		return 25.4;
	if (h < 300)
		return 10.0;
	return 1.0;
}

} // namespace

Clip parseBvh(const std::string &text, const std::string &name, const LoadOptions &opt)
{
	const std::vector<Line> lines = detail::splitLines(text);
	Clip clip;
	clip.path = name;
	clip.skeletonPath = name;
	clip.format = "bvh";
	BvhParser p{ name, opt, lines, 0, 0, clip, 0 };
	p.expect("HIERARCHY");
	p.expect("ROOT");
	const std::string rootName = p.restOfLine("a root joint name");
	p.jointBody(p.addJoint(rootName, -1, false), 0);
	p.expect("MOTION");
	p.expect("Frames:");
	const int fl = p.lineNo();
	const long frames = detail::parseCount(p.next("a frame count"), name, fl, "frame count", opt.maxFrames);
	p.expect("Frame");
	p.expect("Time:");
	const int tl = p.lineNo();
	const double frameTime = p.number("Frame Time");
	if (!(frameTime > 1e-6 && frameTime <= 10.0))
		fail(name, tl, "expected a Frame Time in (1e-6, 10] s");
	double fps = 1.0 / frameTime;
	if (std::fabs(fps - std::round(fps)) < 0.005 * fps)
		fps = std::round(fps); // ".0083333" -> 120
	clip.fps = fps;

	Skeleton &skel = clip.skeleton;
	const size_t nj = skel.joints.size();
	if (p.channelCount == 0)
		fail(name, fl, "the hierarchy declares no channels");
	// Motion lines: exactly one frame per line with every channel.
	const size_t first = p.li;
	if (p.ti != 0)
		fail(name, p.lineNo(), "expected the first frame on a new line after Frame Time");
	const size_t available = lines.size() - first;
	if (available < size_t(frames))
		fail(name, lines.empty() ? 0 : lines.back().number,
		     "file ends after " + std::to_string(available) + " of the " + std::to_string(frames) +
			     " frames declared by Frames:");
	if (available > size_t(frames))
		fail(name, lines[first + size_t(frames)].number,
		     "more motion lines than the " + std::to_string(frames) + " frames declared by Frames:");
	clip.frames = int(frames);
	clip.rootPos.assign(size_t(frames), Eigen::Vector3d::Zero());
	clip.rotation.assign(size_t(frames) * nj, Eigen::Quaterniond::Identity());

	// Unit: decided from the rest skeleton before scaling.
	clip.unitMm = opt.bvhUnitMm > 0 ? opt.bvhUnitMm : guessUnitMm(skel);
	for (auto &j : skel.joints)
		j.offset *= clip.unitMm;

	for (long f = 0; f < frames; ++f) {
		const Line &l = lines[first + size_t(f)];
		if (l.tokens.size() != size_t(p.channelCount))
			fail(name, l.number,
			     "expected " + std::to_string(p.channelCount) +
				     " values per frame (the CHANNELS of the hierarchy), got " +
				     std::to_string(l.tokens.size()));
		size_t k = 0;
		for (size_t j = 0; j < nj; ++j) {
			Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
			Eigen::Vector3d t = Eigen::Vector3d::Zero();
			for (Channel c : skel.joints[j].channels) {
				const double v = detail::parseNumber(l.tokens[k++], name, l.number, "a channel value");
				const int ci = int(c);
				if (ci < 3)
					t[ci] = v;
				else
					q = q * detail::axisQuat(ci - 3, v); // R = R_c1 R_c2 R_c3 (BVH order)
			}
			clip.rotation[size_t(f) * nj + j] = q.normalized();
			if (j == 0)
				clip.rootPos[size_t(f)] = t * clip.unitMm + skel.joints[0].offset;
		}
	}
	return clip;
}

Clip loadBvh(const std::string &path, const LoadOptions &opt) { return parseBvh(detail::readFile(path), path, opt); }

} // namespace pirouette::mocap
