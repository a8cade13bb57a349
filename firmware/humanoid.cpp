// SPDX-License-Identifier: Apache-2.0
#include "humanoid.h"

namespace pirouette::firmware {

namespace {

using Quatf = body::Quat<float>;
using Vec3f = body::Vec3<float>;

// Segment rotation relative to its parent: R = R_a(θ_a) R_b(θ_b) R_c(θ_c)
// over its DOFs in table order (as in body::forwardKinematics).
Quatf segmentLocal(const body::Pose<float> &pose, int segment)
{
	const body::SegmentInfo &info = body::kSegments[size_t(segment)];
	Quatf q = Quatf::Identity();
	for (int k = 0; k < info.dofCount; ++k) {
		const body::DofInfo &d = body::kDofs[size_t(info.firstDof + k)];
		const float half = 0.5f * float(d.sign) * pose.theta[size_t(info.firstDof + k)];
		Quatf r(std::cos(half), 0.f, 0.f, 0.f);
		r.vec()[d.axis] = std::sin(half);
		q = q * r;
	}
	return q;
}

void put(hal::PoseMessage &out, int bone, const Quatf &q, const Vec3f &offset)
{
	out.boneQuat[bone][0] = q.w();
	out.boneQuat[bone][1] = q.x();
	out.boneQuat[bone][2] = q.y();
	out.boneQuat[bone][3] = q.z();
	for (int c = 0; c < 3; ++c)
		out.boneOffsetMm[bone][c] = offset[c];
}

} // namespace

void fillHumanoid(const body::BodyModelF &model, const body::Pose<float> &pose, hal::PoseMessage &out)
{
	using namespace body;
	const Quatf id = Quatf::Identity();
	const Vec3f chest = kChestFraction * model.offset[Head];
	put(out, hal::kHips, pose.root.normalized(), pose.rootPos);
	put(out, hal::kSpine, segmentLocal(pose, Torso), model.offset[Torso]);
	put(out, hal::kChest, id, chest);
	put(out, hal::kNeck, id, model.offset[Head] - chest);
	put(out, hal::kHead, id, kHeadPivot * model.tip[Head]);
	put(out, hal::kLeftUpperArm, segmentLocal(pose, LUpperArm), model.offset[LUpperArm] - chest);
	put(out, hal::kLeftLowerArm, segmentLocal(pose, LForearm), model.offset[LForearm]);
	put(out, hal::kLeftHand, id, model.offset[LHand]);
	put(out, hal::kRightUpperArm, segmentLocal(pose, RUpperArm), model.offset[RUpperArm] - chest);
	put(out, hal::kRightLowerArm, segmentLocal(pose, RForearm), model.offset[RForearm]);
	put(out, hal::kRightHand, id, model.offset[RHand]);
	put(out, hal::kLeftUpperLeg, segmentLocal(pose, LThigh), model.offset[LThigh]);
	put(out, hal::kLeftLowerLeg, segmentLocal(pose, LShin), model.offset[LShin]);
	put(out, hal::kLeftFoot, id, model.offset[LFoot]);
	put(out, hal::kRightUpperLeg, segmentLocal(pose, RThigh), model.offset[RThigh]);
	put(out, hal::kRightLowerLeg, segmentLocal(pose, RShin), model.offset[RShin]);
	put(out, hal::kRightFoot, id, model.offset[RFoot]);
	out.bonesValid = 1;
}

} // namespace pirouette::firmware
