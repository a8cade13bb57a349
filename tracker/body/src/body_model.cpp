// SPDX-License-Identifier: Apache-2.0
#include "pirouette/body/body_model.h"

#include <algorithm>
#include <cstring>

namespace pirouette::body {

namespace {

template<size_t N>
int indexOf(const char *name, const std::array<const char *, N> &names)
{
	if (!name)
		return -1;
	for (size_t i = 0; i < N; ++i)
		if (std::strcmp(name, names[i]) == 0)
			return int(i);
	return -1;
}

} // namespace

int evalJointIndex(const char *name) { return indexOf(name, kEvalJointNames); }

int dofIndex(const char *name)
{
	if (!name)
		return -1;
	for (int i = 0; i < kNumDof; ++i)
		if (std::strcmp(name, kDofs[i].name) == 0)
			return i;
	return -1;
}

int segmentIndex(const char *name)
{
	if (!name)
		return -1;
	for (int i = 0; i < kNumSegments; ++i)
		if (std::strcmp(name, kSegments[i].name) == 0)
			return i;
	return -1;
}

template<typename T>
void BodyModelT<T>::toFlat(std::span<T, kFlatSize> out) const
{
	int k = 0;
	for (int i = 0; i < kNumSegments; ++i)
		for (int c = 0; c < 3; ++c)
			out[k++] = offset[i][c];
	for (int i = 0; i < kNumSegments; ++i)
		for (int c = 0; c < 3; ++c)
			out[k++] = tip[i][c];
	for (int i = 0; i < kNumSegments; ++i)
		out[k++] = radius[i];
	for (int i = 0; i < kNumEvalJoints; ++i)
		for (int c = 0; c < 3; ++c)
			out[k++] = jointOffset[i][c];
}

template<typename T>
void BodyModelT<T>::fromFlat(std::span<const T, kFlatSize> in)
{
	int k = 0;
	for (int i = 0; i < kNumSegments; ++i)
		for (int c = 0; c < 3; ++c)
			offset[i][c] = in[k++];
	for (int i = 0; i < kNumSegments; ++i)
		for (int c = 0; c < 3; ++c)
			tip[i][c] = in[k++];
	for (int i = 0; i < kNumSegments; ++i)
		radius[i] = in[k++];
	for (int i = 0; i < kNumEvalJoints; ++i)
		for (int c = 0; c < 3; ++c)
			jointOffset[i][c] = in[k++];
}

BodyModel defaultBodyModel()
{
	// Round numbers close to CMU subject 05 (mocap::retarget of 05_02), so
	// tests and the simulator get a plausible adult without a mocap file.
	BodyModel m;
	using V = Vec3<double>;
	auto set = [&m](int s, V off, V tip, double r) {
		m.offset[s] = off;
		m.tip[s] = tip;
		m.radius[s] = r;
	};
	set(Pelvis, V(0, 0, 0), V(0, 100, 0), 130);
	set(Torso, V(0, 100, 0), V(0, 420, 0), 150);
	set(Head, V(0, 420, 0), V(0, 250, 0), 100);
	set(LUpperArm, V(170, 400, 0), V(280, 0, 0), 50);
	set(LForearm, V(280, 0, 0), V(250, 0, 0), 40);
	set(LHand, V(250, 0, 0), V(90, 0, 0), 40);
	set(RUpperArm, V(-170, 400, 0), V(-280, 0, 0), 50);
	set(RForearm, V(-280, 0, 0), V(-250, 0, 0), 40);
	set(RHand, V(-250, 0, 0), V(-90, 0, 0), 40);
	set(LThigh, V(90, -90, 40), V(0, -420, 0), 80);
	set(LShin, V(0, -420, 0), V(0, -430, 0), 55);
	set(LFoot, V(0, -430, 0), V(0, -60, 150), 45);
	set(RThigh, V(-90, -90, 40), V(0, -420, 0), 80);
	set(RShin, V(0, -420, 0), V(0, -430, 0), 55);
	set(RFoot, V(0, -430, 0), V(0, -60, 150), 45);
	for (auto &j : m.jointOffset)
		j.setZero();
	m.jointOffset[JThorax] = V(0, 420, 0);
	m.jointOffset[JHead] = V(0, 250, 0);
	return m;
}

template<typename T>
static inline void segmentFrames(const BodyModelT<T> &model, const Pose<T> &pose,
				 std::array<BoneFrame<T>, kNumSegments> &out)
{
	out[Pelvis].rotation = pose.root.toRotationMatrix();
	out[Pelvis].origin = pose.rootPos;
	for (int s = 1; s < kNumSegments; ++s) {
		const SegmentInfo &info = kSegments[s];
		const BoneFrame<T> &p = out[info.parent];
		BoneFrame<T> &f = out[s];
		f.origin.noalias() = p.rotation * model.offset[s];
		f.origin += p.origin;
		f.rotation = p.rotation;
		for (int k = 0; k < info.dofCount; ++k) {
			const int d = info.firstDof + k;
			const T a = T(kDofs[d].sign) * pose.theta[d];
			postRotateAxis(f.rotation, kDofs[d].axis, T(std::cos(a)), T(std::sin(a)));
		}
	}
}

template<typename T>
void boneFrames(const BodyModelT<T> &model, const Pose<T> &pose, std::array<BoneFrame<T>, kNumSegments> &out)
{
	segmentFrames(model, pose, out);
}

template<typename T>
void forwardKinematics(const BodyModelT<T> &model, const Pose<T> &pose, FkResult<T> &out)
{
	segmentFrames(model, pose, out.bones);
	for (int j = 0; j < kNumEvalJoints; ++j) {
		const BoneFrame<T> &f = out.bones[kEvalJointSegment[j]];
		out.joints[j].noalias() = f.rotation * model.jointOffset[j];
		out.joints[j] += f.origin;
	}
}

template<typename T>
void clampToLimits(Pose<T> &pose)
{
	for (int d = 0; d < kNumDof; ++d)
		if (kDofs[d].maxRad - kDofs[d].minRad < 1.99f * 3.14159265f)
			pose.theta[d] = std::clamp(pose.theta[d], T(kDofs[d].minRad), T(kDofs[d].maxRad));
}

template struct BodyModelT<float>;
template struct BodyModelT<double>;
template void forwardKinematics<float>(const BodyModelT<float> &, const Pose<float> &, FkResult<float> &);
template void forwardKinematics<double>(const BodyModelT<double> &, const Pose<double> &, FkResult<double> &);
template void boneFrames<float>(const BodyModelT<float> &, const Pose<float> &,
				std::array<BoneFrame<float>, kNumSegments> &);
template void boneFrames<double>(const BodyModelT<double> &, const Pose<double> &,
				 std::array<BoneFrame<double>, kNumSegments> &);
template void clampToLimits<float>(Pose<float> &);
template void clampToLimits<double>(Pose<double> &);

} // namespace pirouette::body
