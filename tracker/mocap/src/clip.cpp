// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <initializer_list>

#include "text.h"

namespace pirouette::mocap {

int Skeleton::find(const std::string &name) const
{
	for (size_t i = 0; i < joints.size(); ++i)
		if (joints[i].name == name)
			return int(i);
	return -1;
}

int Skeleton::childEndSite(int joint) const
{
	for (size_t i = 0; i < joints.size(); ++i)
		if (joints[i].parent == joint && joints[i].endSite)
			return int(i);
	return -1;
}

static bool endsWith(const std::string &s, const std::string &suffix)
{
	return s.size() >= suffix.size() &&
	       detail::iequals(std::string_view(s).substr(s.size() - suffix.size()), suffix);
}

Clip loadClip(const std::string &path, const std::string &asfPath, const LoadOptions &opt)
{
	if (endsWith(path, ".amc")) {
		if (asfPath.empty())
			detail::fail(path, 0, "an AMC clip needs its ASF skeleton (give the .asf file too)");
		return loadAsfAmc(asfPath, path, opt);
	}
	if (endsWith(path, ".asf") && !asfPath.empty() && endsWith(asfPath, ".amc"))
		return loadAsfAmc(path, asfPath, opt);
	return loadBvh(path, opt);
}

void sourceGlobals(const Clip &clip, int frame, std::vector<Eigen::Vector3d> &pos, std::vector<Eigen::Quaterniond> &rot)
{
	const auto &js = clip.skeleton.joints;
	pos.resize(js.size());
	rot.resize(js.size());
	for (size_t i = 0; i < js.size(); ++i) {
		const int p = js[i].parent;
		if (p < 0) {
			pos[i] = clip.rootPos[size_t(frame)];
			rot[i] = clip.rot(frame, int(i));
		} else {
			pos[i] = pos[size_t(p)] + rot[size_t(p)] * js[i].offset;
			rot[i] = rot[size_t(p)] * clip.rot(frame, int(i));
		}
	}
}

void sourcePositions(const Clip &clip, int frame, std::vector<Eigen::Vector3d> &pos)
{
	std::vector<Eigen::Quaterniond> rot;
	sourceGlobals(clip, frame, pos, rot);
}

std::array<int, body::kNumEvalJoints> mapEvalJoints(const Skeleton &skel)
{
	// Candidate names, first match wins: CMU ASF / IMUSim BVH, cgspeed
	// MotionBuilder, cgspeed 3ds Max, other common rigs. The CMU "wrist" is
	// the start of the hand bone (the lwrist bone is a forearm-twist segment,
	// data README); the head joint is the end of the head bone.
	using L = std::initializer_list<const char *>;
	auto pick = [&](L names) {
		for (const char *n : names) {
			const int j = skel.find(n);
			if (j >= 0)
				return j;
		}
		return -1;
	};
	std::array<int, body::kNumEvalJoints> m{};
	if (skel.find("l_upper_arm") >= 0 && skel.find("torso") >= 0) {
		// Our own writer (writeBvh): one joint per body segment.
		const int headSeg = skel.find("head");
		m[body::JPelvis] = 0;
		m[body::JThorax] = headSeg;
		m[body::JHead] = headSeg >= 0 ? skel.childEndSite(headSeg) : -1;
		m[body::JLShoulder] = skel.find("l_upper_arm");
		m[body::JRShoulder] = skel.find("r_upper_arm");
		m[body::JLElbow] = skel.find("l_forearm");
		m[body::JRElbow] = skel.find("r_forearm");
		m[body::JLWrist] = skel.find("l_hand");
		m[body::JRWrist] = skel.find("r_hand");
		m[body::JLHip] = skel.find("l_thigh");
		m[body::JRHip] = skel.find("r_thigh");
		m[body::JLKnee] = skel.find("l_shin");
		m[body::JRKnee] = skel.find("r_shin");
		m[body::JLAnkle] = skel.find("l_foot");
		m[body::JRAnkle] = skel.find("r_foot");
		return m;
	}
	m[body::JPelvis] = skel.joints.empty() ? -1 : 0;
	m[body::JThorax] = pick(L{ "lowerneck", "Neck", "neck" });
	const int head = pick(L{ "head", "Head" });
	m[body::JHead] = head >= 0 ? skel.childEndSite(head) : -1;
	m[body::JLShoulder] = pick(L{ "lhumerus", "LeftArm", "LeftUpArm", "LeftShoulder", "l_shoulder" });
	m[body::JRShoulder] = pick(L{ "rhumerus", "RightArm", "RightUpArm", "RightShoulder", "r_shoulder" });
	m[body::JLElbow] = pick(L{ "lradius", "LeftForeArm", "LeftLowArm", "LeftElbow", "l_elbow" });
	m[body::JRElbow] = pick(L{ "rradius", "RightForeArm", "RightLowArm", "RightElbow", "r_elbow" });
	m[body::JLWrist] = pick(L{ "lhand", "LeftHand", "l_wrist" });
	m[body::JRWrist] = pick(L{ "rhand", "RightHand", "r_wrist" });
	m[body::JLHip] = pick(L{ "lfemur", "LeftUpLeg", "LeftHip", "LeftThigh", "l_hip" });
	m[body::JRHip] = pick(L{ "rfemur", "RightUpLeg", "RightHip", "RightThigh", "r_hip" });
	m[body::JLKnee] = pick(L{ "ltibia", "LeftLeg", "LeftKnee", "LeftShin", "LeftLowLeg", "l_knee" });
	m[body::JRKnee] = pick(L{ "rtibia", "RightLeg", "RightKnee", "RightShin", "RightLowLeg", "r_knee" });
	m[body::JLAnkle] = pick(L{ "lfoot", "LeftFoot", "LeftAnkle", "l_ankle" });
	m[body::JRAnkle] = pick(L{ "rfoot", "RightFoot", "RightAnkle", "r_ankle" });
	return m;
}

} // namespace pirouette::mocap
