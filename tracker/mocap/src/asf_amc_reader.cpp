// SPDX-License-Identifier: Apache-2.0
// Acclaim ASF/AMC reader, as CMU ships it (:units length scale, root order
// and axis, per-bone axis and dof, :FULLY-SPECIFIED, :DEGREES/:RADIANS).
//
// Each bone b becomes the joint at its start point with local rotation
// L_b = C_b M_b C_b^-1 in the world-aligned rest frame (C_b: the bone's `axis`
// frame, M_b: the AMC rotation composed in `dof` order, first listed applied
// first; the same convention the cgspeed BVH files use, see the data README).

#include <algorithm>
#include <cmath>
#include <map>

#include "text.h"

namespace pirouette::mocap {

using detail::fail;
using detail::iequals;
using detail::Line;

namespace {

struct Bone {
	std::string name;
	int line = 0;
	Eigen::Vector3d direction{ 0, 0, 0 };
	double length = 0;
	Eigen::Quaterniond axis = Eigen::Quaterniond::Identity(); // C_b
	std::vector<int> dofs;                                    // 0..2 = rx ry rz
	int parent = -2;                                          // bone index, -1 = root, -2 = not in :hierarchy
	std::vector<int> children;
	int joint = -1;
};

int axisIndex(char c)
{
	if (c == 'x' || c == 'X')
		return 0;
	if (c == 'y' || c == 'Y')
		return 1;
	if (c == 'z' || c == 'Z')
		return 2;
	return -1;
}

// Rotation of angles a (in `order`, e.g. "XYZ" = about X first) as
// q = q_last ... q_first.
Eigen::Quaterniond composeOrder(const std::string &order, const double a[3], double toDeg, const std::string &file,
				int line)
{
	if (order.size() != 3)
		fail(file, line, "expected a rotation order of 3 axes like XYZ, got '" + order.substr(0, 20) + "'");
	int seen = 0;
	Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
	for (int i = 0; i < 3; ++i) {
		const int ax = axisIndex(order[size_t(i)]);
		if (ax < 0 || (seen & (1 << ax)))
			fail(file, line, "expected a rotation order of X, Y, Z each once, got '" + order + "'");
		seen |= 1 << ax;
		q = detail::axisQuat(ax, a[i] * toDeg) * q;
	}
	return q;
}

struct Asf {
	double unitMm = 25.4 / 0.45;
	double angleToDeg = 1.0;    // ASF `angle`
	std::vector<int> rootOrder; // 0..2 = TX TY TZ, 3..5 = RX RY RZ
	Eigen::Quaterniond rootAxis = Eigen::Quaterniond::Identity();
	std::vector<Bone> bones;
	std::map<std::string, int> byName;
};

Asf parseAsf(const std::string &text, const std::string &file, const LoadOptions &opt)
{
	Asf asf;
	const std::vector<Line> lines = detail::splitLines(text);
	enum class Sec { None, Version, Name, Units, Doc, Root, Bones, Hierarchy, Other } sec = Sec::None;
	Bone *bone = nullptr;
	bool inHierarchy = false, sawRoot = false, sawBones = false, sawHierarchy = false;
	std::string rootAxisOrder = "XYZ";
	double rootOrient[3] = { 0, 0, 0 };
	int rootOrientLine = 0;
	for (const Line &l : lines) {
		std::vector<std::string_view> tok = l.tokens;
		if (tok[0][0] == '#')
			continue;
		if (tok[0][0] == ':') {
			const std::string_view s = tok[0];
			if (bone)
				fail(file, l.number,
				     "expected 'end' of bone '" + bone->name + "' before " + std::string(s));
			if (s == ":version")
				sec = Sec::Version;
			else if (s == ":name")
				sec = Sec::Name;
			else if (s == ":units")
				sec = Sec::Units;
			else if (s == ":documentation")
				sec = Sec::Doc;
			else if (s == ":root")
				sec = Sec::Root, sawRoot = true;
			else if (s == ":bonedata")
				sec = Sec::Bones, sawBones = true;
			else if (s == ":hierarchy")
				sec = Sec::Hierarchy, sawHierarchy = true;
			else
				sec = Sec::Other;
			tok.erase(tok.begin());
			if (tok.empty() || sec == Sec::Version || sec == Sec::Name || sec == Sec::Doc ||
			    sec == Sec::Other)
				continue;
		}
		const std::string_view key = tok[0];
		auto need = [&](size_t n, const char *what) {
			if (tok.size() < n + 1)
				fail(file, l.number,
				     "expected " + std::to_string(n) + " value(s) after '" + std::string(key) + "' (" +
					     what + ")");
		};
		auto num = [&](size_t i, const char *what) {
			return detail::parseNumber(tok[i], file, l.number, what);
		};
		switch (sec) {
		case Sec::Units:
			// "mass 1.0 length 0.45 angle deg", one pair per line or all on one.
			for (size_t i = 0; i + 1 < tok.size() || i < tok.size(); i += 2) {
				if (i + 1 >= tok.size())
					fail(file, l.number,
					     "expected a value after '" + std::string(tok[i]) + "' in :units");
				if (tok[i] == "length") {
					const double len =
						detail::parseNumber(tok[i + 1], file, l.number, ":units length");
					if (!(len > 1e-6 && len < 1e6))
						fail(file, l.number, "expected a positive :units length");
					asf.unitMm = 25.4 / len; // Acclaim: 1 unit = 1/length inch
				} else if (tok[i] == "angle") {
					if (iequals(tok[i + 1], "deg"))
						asf.angleToDeg = 1.0;
					else if (iequals(tok[i + 1], "rad"))
						asf.angleToDeg = 180.0 / M_PI;
					else
						fail(file, l.number, "expected 'deg' or 'rad' after angle");
				}
			}
			break;
		case Sec::Root:
			if (key == "order") {
				for (size_t i = 1; i < tok.size(); ++i) {
					static const char *names[] = { "TX", "TY", "TZ", "RX", "RY", "RZ" };
					int k = -1;
					for (int c = 0; c < 6; ++c)
						if (iequals(tok[i], names[c]))
							k = c;
					if (k < 0 || std::count(asf.rootOrder.begin(), asf.rootOrder.end(), k))
						fail(file, l.number,
						     "expected root order entries TX TY TZ RX RY RZ (each once), got '" +
							     std::string(tok[i].substr(0, 20)) + "'");
					asf.rootOrder.push_back(k);
				}
			} else if (key == "axis") {
				need(1, "rotation order");
				rootAxisOrder = std::string(tok[1]);
			} else if (key == "position") {
				need(3, "x y z");
				for (int c = 0; c < 3; ++c)
					num(size_t(c + 1), "root position");
			} else if (key == "orientation") {
				need(3, "three angles");
				for (int c = 0; c < 3; ++c)
					rootOrient[c] = num(size_t(c + 1), "root orientation");
				rootOrientLine = l.number;
			} else {
				fail(file, l.number,
				     "expected order, axis, position or orientation in :root, got '" +
					     std::string(key.substr(0, 40)) + "'");
			}
			break;
		case Sec::Bones:
			if (key == "begin") {
				if (bone)
					fail(file, l.number, "expected 'end' before a new 'begin'");
				if (int(asf.bones.size()) >= opt.maxJoints)
					fail(file, l.number, "more than " + std::to_string(opt.maxJoints) + " bones");
				asf.bones.emplace_back();
				bone = &asf.bones.back();
				bone->line = l.number;
			} else if (!bone) {
				fail(file, l.number,
				     "expected 'begin' of a bone, got '" + std::string(key.substr(0, 40)) + "'");
			} else if (key == "end") {
				if (bone->name.empty())
					fail(file, l.number, "bone without a name");
				if (asf.byName.count(bone->name) || bone->name == "root")
					fail(file, l.number, "bone name '" + bone->name + "' used twice");
				asf.byName[bone->name] = int(asf.bones.size()) - 1;
				bone = nullptr;
			} else if (key == "id" || key == "bodymass" || key == "cofmass") {
				// not needed
			} else if (key == "name") {
				need(1, "bone name");
				bone->name = std::string(tok[1]);
			} else if (key == "direction") {
				need(3, "x y z");
				for (int c = 0; c < 3; ++c)
					bone->direction[c] = num(size_t(c + 1), "direction");
			} else if (key == "length") {
				need(1, "length");
				bone->length = num(1, "length");
				if (bone->length < 0 || bone->length > 1e5)
					fail(file, l.number, "expected a bone length in [0, 1e5]");
			} else if (key == "axis") {
				need(4, "three angles and an order like XYZ");
				double a[3];
				for (int c = 0; c < 3; ++c)
					a[c] = num(size_t(c + 1), "axis angle");
				bone->axis = composeOrder(std::string(tok[4]), a, asf.angleToDeg, file, l.number);
			} else if (key == "dof") {
				for (size_t i = 1; i < tok.size(); ++i) {
					int k = -1;
					if (tok[i].size() == 2 && (tok[i][0] == 'r' || tok[i][0] == 'R'))
						k = axisIndex(tok[i][1]);
					if (k < 0)
						fail(file, l.number,
						     "unsupported dof '" + std::string(tok[i].substr(0, 20)) +
							     "' (only rx ry rz)");
					if (std::count(bone->dofs.begin(), bone->dofs.end(), k))
						fail(file, l.number, "dof '" + std::string(tok[i]) + "' listed twice");
					bone->dofs.push_back(k);
				}
			} else if (key == "limits" || key[0] == '(') {
				// Limits are not used for reading motion.
			} else {
				fail(file, l.number, "unexpected '" + std::string(key.substr(0, 40)) + "' in a bone");
			}
			break;
		case Sec::Hierarchy:
			if (key == "begin") {
				inHierarchy = true;
			} else if (key == "end") {
				inHierarchy = false;
			} else if (!inHierarchy) {
				fail(file, l.number, "expected 'begin' in :hierarchy");
			} else {
				int parent = -1;
				if (key != "root") {
					auto it = asf.byName.find(std::string(key));
					if (it == asf.byName.end())
						fail(file, l.number,
						     "unknown bone '" + std::string(key.substr(0, 40)) +
							     "' in :hierarchy");
					parent = it->second;
				}
				for (size_t i = 1; i < tok.size(); ++i) {
					auto it = asf.byName.find(std::string(tok[i]));
					if (it == asf.byName.end())
						fail(file, l.number,
						     "unknown bone '" + std::string(tok[i].substr(0, 40)) +
							     "' in :hierarchy");
					Bone &c = asf.bones[size_t(it->second)];
					if (c.parent != -2)
						fail(file, l.number, "bone '" + c.name + "' has two parents");
					c.parent = parent;
					if (parent >= 0)
						asf.bones[size_t(parent)].children.push_back(it->second);
				}
			}
			break;
		default:
			break;
		}
	}
	const int lastLine = lines.empty() ? 0 : lines.back().number;
	if (bone)
		fail(file, lastLine, "unexpected end of file, expected 'end' of bone '" + bone->name + "'");
	if (!sawRoot || !sawBones || !sawHierarchy)
		fail(file, lastLine, "expected :root, :bonedata and :hierarchy sections");
	if (asf.rootOrder.empty())
		asf.rootOrder = { 0, 1, 2, 3, 4, 5 };
	asf.rootAxis = composeOrder(rootAxisOrder, rootOrient, asf.angleToDeg, file, rootOrientLine);
	for (const Bone &b : asf.bones)
		if (b.parent == -2)
			fail(file, b.line, "bone '" + b.name + "' is not in :hierarchy");
	return asf;
}

} // namespace

Clip parseAsfAmc(const std::string &asfText, const std::string &asfName, const std::string &amcText,
		 const std::string &amcName, const LoadOptions &opt)
{
	Asf asf = parseAsf(asfText, asfName, opt);
	Clip clip;
	clip.path = amcName;
	clip.skeletonPath = asfName;
	clip.format = "amc";
	clip.fps = 120.0; // AMC has no rate; CMU captured at 120 Hz
	clip.unitMm = asf.unitMm;
	Skeleton &skel = clip.skeleton;

	// Joints in depth-first order from the root (parents before children;
	// a cycle in :hierarchy never reaches the root and is caught below).
	SkeletonJoint root;
	root.name = "root";
	skel.joints.push_back(root);
	std::vector<std::pair<int, int>> stack; // (bone, parent joint)
	for (int b = int(asf.bones.size()) - 1; b >= 0; --b)
		if (asf.bones[size_t(b)].parent == -1)
			stack.push_back({ b, 0 });
	int visited = 0;
	while (!stack.empty()) {
		auto [b, pj] = stack.back();
		stack.pop_back();
		Bone &bone = asf.bones[size_t(b)];
		++visited;
		SkeletonJoint j;
		j.name = bone.name;
		j.parent = pj;
		if (bone.parent >= 0) {
			const Bone &pb = asf.bones[size_t(bone.parent)];
			const double n = pb.direction.norm();
			j.offset = n > 1e-12 ? Eigen::Vector3d(pb.direction / n * pb.length * asf.unitMm)
					     : Eigen::Vector3d::Zero();
		}
		skel.joints.push_back(j);
		bone.joint = int(skel.joints.size()) - 1;
		if (bone.children.empty()) {
			SkeletonJoint e;
			e.name = bone.name + "_end";
			e.parent = bone.joint;
			e.endSite = true;
			const double n = bone.direction.norm();
			e.offset = n > 1e-12 ? Eigen::Vector3d(bone.direction / n * bone.length * asf.unitMm)
					     : Eigen::Vector3d::Zero();
			skel.joints.push_back(e);
		}
		for (auto it = bone.children.rbegin(); it != bone.children.rend(); ++it)
			stack.push_back({ *it, bone.joint });
	}
	if (visited != int(asf.bones.size()))
		fail(asfName, 0, ":hierarchy has a cycle or a bone not reachable from root");

	// AMC.
	const std::vector<Line> lines = detail::splitLines(amcText);
	const size_t nj = skel.joints.size();
	double toDeg = 1.0;
	size_t li = 0;
	for (; li < lines.size(); ++li) {
		const std::string_view t = lines[li].tokens[0];
		if (t[0] == '#')
			continue;
		if (t[0] != ':')
			break;
		if (iequals(t, ":RADIANS"))
			toDeg = 180.0 / M_PI;
		else if (iequals(t, ":DEGREES"))
			toDeg = 1.0;
	}
	const int dofBones =
		int(std::count_if(asf.bones.begin(), asf.bones.end(), [](const Bone &b) { return !b.dofs.empty(); }));
	std::vector<int> seenFrame(asf.bones.size(), -1);
	bool rootSeen = false;
	int listed = 0;
	long expectFrame = -1;
	auto closeFrame = [&](int line) {
		if (clip.frames == 0)
			return;
		if (!rootSeen || listed != dofBones) {
			std::string missing = rootSeen ? std::string() : std::string("root");
			for (const Bone &b : asf.bones)
				if (!b.dofs.empty() && seenFrame[size_t(&b - asf.bones.data())] != clip.frames - 1) {
					missing = b.name;
					break;
				}
			fail(amcName, line,
			     "frame " + std::to_string(expectFrame - 1) + " does not list bone '" + missing + "'");
		}
	};
	for (; li < lines.size(); ++li) {
		const Line &l = lines[li];
		const std::string_view t = l.tokens[0];
		if (t[0] == '#')
			continue;
		if (l.tokens.size() == 1 && t[0] >= '0' && t[0] <= '9') {
			closeFrame(l.number);
			const long n = detail::parseCount(t, amcName, l.number, "frame number", 1'000'000'000);
			if (expectFrame >= 0 && n != expectFrame)
				fail(amcName, l.number,
				     "expected frame number " + std::to_string(expectFrame) + ", got " +
					     std::string(t));
			if (clip.frames >= opt.maxFrames)
				fail(amcName, l.number, "more than " + std::to_string(opt.maxFrames) + " frames");
			expectFrame = n + 1;
			++clip.frames;
			clip.rootPos.push_back(Eigen::Vector3d::Zero());
			clip.rotation.resize(size_t(clip.frames) * nj, Eigen::Quaterniond::Identity());
			rootSeen = false;
			listed = 0;
			continue;
		}
		if (clip.frames == 0)
			fail(amcName, l.number,
			     "expected a frame number before bone values, got '" + std::string(t.substr(0, 40)) + "'");
		const size_t f = size_t(clip.frames - 1);
		const std::string name(t);
		if (name == "root") {
			if (rootSeen)
				fail(amcName, l.number, "bone 'root' listed twice in one frame");
			rootSeen = true;
			if (l.tokens.size() != asf.rootOrder.size() + 1)
				fail(amcName, l.number,
				     "expected " + std::to_string(asf.rootOrder.size()) +
					     " values for 'root' (ASF root order), got " +
					     std::to_string(l.tokens.size() - 1));
			Eigen::Vector3d tr = Eigen::Vector3d::Zero();
			double rot[3] = { 0, 0, 0 };
			std::string order;
			for (size_t i = 0; i < asf.rootOrder.size(); ++i) {
				const double v =
					detail::parseNumber(l.tokens[i + 1], amcName, l.number, "a root value");
				const int k = asf.rootOrder[i];
				if (k < 3) {
					tr[k] = v;
				} else {
					rot[order.size()] = v;
					order += char('X' + (k - 3));
				}
			}
			Eigen::Quaterniond m = Eigen::Quaterniond::Identity();
			for (size_t i = 0; i < order.size(); ++i)
				m = detail::axisQuat(order[i] - 'X', rot[i] * toDeg) * m;
			clip.rootPos[f] = tr * asf.unitMm;
			clip.rot(int(f), 0) = (asf.rootAxis * m * asf.rootAxis.conjugate()).normalized();
			continue;
		}
		auto it = asf.byName.find(name);
		if (it == asf.byName.end())
			fail(amcName, l.number, "unknown bone '" + name.substr(0, 40) + "' (not in " + asfName + ")");
		Bone &b = asf.bones[size_t(it->second)];
		if (seenFrame[size_t(it->second)] == clip.frames - 1)
			fail(amcName, l.number, "bone '" + name + "' listed twice in one frame");
		seenFrame[size_t(it->second)] = clip.frames - 1;
		if (l.tokens.size() != b.dofs.size() + 1)
			fail(amcName, l.number,
			     "expected " + std::to_string(b.dofs.size()) + " values for bone '" + name +
				     "' (its ASF dof), got " + std::to_string(l.tokens.size() - 1));
		if (!b.dofs.empty())
			++listed;
		Eigen::Quaterniond m = Eigen::Quaterniond::Identity();
		for (size_t i = 0; i < b.dofs.size(); ++i) {
			const double v = detail::parseNumber(l.tokens[i + 1], amcName, l.number, "a bone value");
			m = detail::axisQuat(b.dofs[i], v * toDeg) * m;
		}
		clip.rot(int(f), b.joint) = (b.axis * m * b.axis.conjugate()).normalized();
	}
	closeFrame(lines.empty() ? 0 : lines.back().number);
	if (clip.frames == 0)
		fail(amcName, lines.empty() ? 0 : lines.back().number, "no frames");
	return clip;
}

Clip loadAsfAmc(const std::string &asfPath, const std::string &amcPath, const LoadOptions &opt)
{
	return parseAsfAmc(detail::readFile(asfPath), asfPath, detail::readFile(amcPath), amcPath, opt);
}

} // namespace pirouette::mocap
