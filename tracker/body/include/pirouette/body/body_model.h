// SPDX-License-Identifier: Apache-2.0
#pragma once

// The articulated body model of paper §3: 19 one-degree-of-freedom rotational
// joints (multi-DOF joints are chains of 1-DOF joints on orthogonal axes with
// zero length between them), a root orientation quaternion and a root
// position. Segment (bone) offsets are per subject, in mm, taken from the
// source skeleton by mocap::retarget().
//
// World frame: mm, Y up, floor at Y ≈ 0 (CMU convention; the renderer and the
// rig calibration use the same frame). At θ = 0 and identity root the model
// stands in a T-pose facing +Z with its left side at +X: legs straight down
// (-Y), arms sideways (left arm +X, right arm -X), torso and head up (+Y).
// Every segment frame then equals the world frame (up to translation).
//
// The joint table (kDofs) is documented in config/body/joints.yaml and
// docs/body-model.md, with the retargeting residual that motivated it.

#include <array>
#include <cstdint>
#include <span>

#include "pirouette/body/rotation.h"

namespace pirouette::body {

inline constexpr int kNumDof = 19;
inline constexpr int kNumSegments = 15;
inline constexpr int kNumEvalJoints = 15;

// Bone frames, in FK order (every parent before its children). Hand and foot
// have no DOF of their own: they are rigid with forearm and shin, and exist so
// the appearance model and the renderer can attach blobs/ellipsoids to them.
enum Segment : uint8_t {
	Pelvis = 0, // root: rotation = root quaternion, origin = root position
	Torso,      // spine joint (3 DOF) on the pelvis; carries thorax, shoulders, neck
	Head,       // rigid on the torso (origin at the neck base, the thorax joint)
	LUpperArm,  // shoulder (3 DOF) on the torso
	LForearm,   // elbow (1 DOF)
	LHand,      // rigid, origin at the wrist
	RUpperArm,
	RForearm,
	RHand,
	LThigh, // hip (3 DOF) on the pelvis
	LShin,  // knee (1 DOF)
	LFoot,  // rigid, origin at the ankle
	RThigh,
	RShin,
	RFoot,
};

// The 15 evaluation joints (HumanEva-style errors), fixed order. Their names
// (evalJointName) are the `joint` column of groundtruth.csv and the order of
// hal::PoseMessage::jointsMm.
enum EvalJoint : uint8_t {
	JPelvis = 0,
	JThorax,
	JHead,
	JLShoulder,
	JRShoulder,
	JLElbow,
	JRElbow,
	JLWrist,
	JRWrist,
	JLHip,
	JRHip,
	JLKnee,
	JRKnee,
	JLAnkle,
	JRAnkle,
};

struct SegmentInfo {
	const char *name;
	int8_t parent;   // -1 for the pelvis
	int8_t firstDof; // index into kDofs, -1 if rigid
	int8_t dofCount; // 0, 1 or 3
};

// One 1-DOF rotational joint: rotates `segment` relative to its parent about
// `axis` (0 = X, 1 = Y, 2 = Z, of the frame after the previous DOF of the same
// segment) times `sign`. A segment's rotation relative to its parent is the
// product of its DOF rotations in table order: R = R_a(θ_a) R_b(θ_b) R_c(θ_c).
struct DofInfo {
	const char *name;
	uint8_t segment;
	uint8_t axis;
	int8_t sign;
	float minRad; // limits, radians: CMU ASF limits widened to the shared clips' range
	float maxRad;
};

inline constexpr float kDeg = 3.14159265358979f / 180.f;

// Choice (see docs/body-model.md): spine 3, shoulders 3+3, elbows 1+1, hips
// 3+3, knees 1+1 = 19; the neck/head is rigid on the torso. Twist about the
// bone is always the last DOF of a 3-DOF joint and the first DOF is the axis
// the bone rarely points along, which keeps gimbal lock away from common poses.
// Signs: spine_x > 0 bends forward; hip_x < 0 swings the leg forward
// (flexion, as CMU); knee > 0 flexes; elbow > 0 flexes (forearm forward when
// the upper arm points sideways).
inline constexpr std::array<DofInfo, kNumDof> kDofs{ {
	{ "spine_x", Torso, 0, 1, -80 * kDeg, 100 * kDeg },
	{ "spine_z", Torso, 2, 1, -60 * kDeg, 60 * kDeg },
	{ "spine_y", Torso, 1, 1, -60 * kDeg, 60 * kDeg },
	{ "l_shoulder_z", LUpperArm, 2, 1, -180 * kDeg, 180 * kDeg },
	{ "l_shoulder_y", LUpperArm, 1, 1, -180 * kDeg, 180 * kDeg },
	{ "l_shoulder_x", LUpperArm, 0, 1, -180 * kDeg, 180 * kDeg },
	{ "l_elbow", LForearm, 1, -1, -10 * kDeg, 170 * kDeg },
	{ "r_shoulder_z", RUpperArm, 2, 1, -180 * kDeg, 180 * kDeg },
	{ "r_shoulder_y", RUpperArm, 1, 1, -180 * kDeg, 180 * kDeg },
	{ "r_shoulder_x", RUpperArm, 0, 1, -180 * kDeg, 180 * kDeg },
	{ "r_elbow", RForearm, 1, 1, -10 * kDeg, 170 * kDeg },
	{ "l_hip_x", LThigh, 0, 1, -180 * kDeg, 60 * kDeg },
	{ "l_hip_z", LThigh, 2, 1, -70 * kDeg, 120 * kDeg },
	{ "l_hip_y", LThigh, 1, 1, -90 * kDeg, 90 * kDeg },
	{ "l_knee", LShin, 0, 1, -10 * kDeg, 170 * kDeg },
	{ "r_hip_x", RThigh, 0, 1, -180 * kDeg, 60 * kDeg },
	{ "r_hip_z", RThigh, 2, 1, -120 * kDeg, 70 * kDeg },
	{ "r_hip_y", RThigh, 1, 1, -90 * kDeg, 90 * kDeg },
	{ "r_knee", RShin, 0, 1, -10 * kDeg, 170 * kDeg },
} };

inline constexpr std::array<SegmentInfo, kNumSegments> kSegments{ {
	{ "pelvis", -1, -1, 0 },
	{ "torso", Pelvis, 0, 3 },
	{ "head", Torso, -1, 0 },
	{ "l_upper_arm", Torso, 3, 3 },
	{ "l_forearm", LUpperArm, 6, 1 },
	{ "l_hand", LForearm, -1, 0 },
	{ "r_upper_arm", Torso, 7, 3 },
	{ "r_forearm", RUpperArm, 10, 1 },
	{ "r_hand", RForearm, -1, 0 },
	{ "l_thigh", Pelvis, 11, 3 },
	{ "l_shin", LThigh, 14, 1 },
	{ "l_foot", LShin, -1, 0 },
	{ "r_thigh", Pelvis, 15, 3 },
	{ "r_shin", RThigh, 18, 1 },
	{ "r_foot", RShin, -1, 0 },
} };

// Names of the evaluation joints: the groundtruth.csv `joint` column.
inline constexpr std::array<const char *, kNumEvalJoints> kEvalJointNames{ {
	"pelvis",
	"thorax",
	"head",
	"l_shoulder",
	"r_shoulder",
	"l_elbow",
	"r_elbow",
	"l_wrist",
	"r_wrist",
	"l_hip",
	"r_hip",
	"l_knee",
	"r_knee",
	"l_ankle",
	"r_ankle",
} };

// Segment each evaluation joint is attached to (its offset lives in
// BodyModelT::jointOffset, in that segment's frame).
inline constexpr std::array<uint8_t, kNumEvalJoints> kEvalJointSegment{ {
	Pelvis,
	Torso,
	Head,
	LUpperArm,
	RUpperArm,
	LForearm,
	RForearm,
	LHand,
	RHand,
	LThigh,
	RThigh,
	LShin,
	RShin,
	LFoot,
	RFoot,
} };

// Returns the index for a name ("l_knee"), or -1.
int evalJointIndex(const char *name);
int dofIndex(const char *name);
int segmentIndex(const char *name);

// Per-subject geometry. POD (fixed arrays, no pointers), so it can be stored
// verbatim or via toFlat()/fromFlat() in the model image.
template<typename T>
struct BodyModelT {
	// Origin of each segment in its parent's frame (mm). Pelvis: unused (0).
	std::array<Vec3<T>, kNumSegments> offset{};
	// End point of each segment in its own frame (mm): knee for the thigh,
	// head top for the head, toe tip for the foot, hand tip for the hand.
	// For rendering ellipsoids/capsules from origin to tip.
	std::array<Vec3<T>, kNumSegments> tip{};
	// Nominal radius of each segment (mm) for rendering; not from mocap.
	std::array<T, kNumSegments> radius{};
	// Each evaluation joint in its segment's frame (kEvalJointSegment), mm.
	std::array<Vec3<T>, kNumEvalJoints> jointOffset{};

	template<typename U>
	BodyModelT<U> cast() const
	{
		BodyModelT<U> m;
		for (int i = 0; i < kNumSegments; ++i) {
			m.offset[i] = offset[i].template cast<U>();
			m.tip[i] = tip[i].template cast<U>();
			m.radius[i] = U(radius[i]);
		}
		for (int i = 0; i < kNumEvalJoints; ++i)
			m.jointOffset[i] = jointOffset[i].template cast<U>();
		return m;
	}

	// Flat serialisation: offset (15x3), tip (15x3), radius (15),
	// jointOffset (15x3) = 150 values, this order, mm.
	static constexpr int kFlatSize = kNumSegments * 7 + kNumEvalJoints * 3;
	void toFlat(std::span<T, kFlatSize> out) const;
	void fromFlat(std::span<const T, kFlatSize> in);
};

using BodyModel = BodyModelT<double>;
using BodyModelF = BodyModelT<float>;

// A generic adult (≈1.75 m), for tests and the simulator when no subject is
// given. Values: see defaultBodyModel() in body_model.cpp and docs.
BodyModel defaultBodyModel();

// Paper §3: c_i = [θ_i, q_i, p_i].
template<typename T>
struct Pose {
	std::array<T, kNumDof> theta{};     // rad, kDofs order
	Quat<T> root = Quat<T>::Identity(); // pelvis orientation, world <- pelvis
	Vec3<T> rootPos = Vec3<T>::Zero();  // pelvis origin in world, mm

	template<typename U>
	Pose<U> cast() const
	{
		Pose<U> p;
		for (int i = 0; i < kNumDof; ++i)
			p.theta[i] = U(theta[i]);
		p.root = root.template cast<U>();
		p.rootPos = rootPos.template cast<U>();
		return p;
	}
};

// World pose of one segment: p_world = rotation * p_segment + origin (mm).
// Same convention as evidence::BoneFrame (copy rotation/origin as float).
template<typename T>
struct BoneFrame {
	Mat3<T> rotation = Mat3<T>::Identity();
	Vec3<T> origin = Vec3<T>::Zero();
};

template<typename T>
struct FkResult {
	std::array<BoneFrame<T>, kNumSegments> bones; // kSegments order
	std::array<Vec3<T>, kNumEvalJoints> joints;   // world mm, EvalJoint order
};

// Forward kinematics. Fixed-size, allocation-free, no exceptions; the float
// version is the particle filter's per-particle call. The root quaternion is
// used as given (normalise it if it drifts).
template<typename T>
void forwardKinematics(const BodyModelT<T> &model, const Pose<T> &pose, FkResult<T> &out);

// Only the bone frames (skips the 15 joint positions).
template<typename T>
void boneFrames(const BodyModelT<T> &model, const Pose<T> &pose, std::array<BoneFrame<T>, kNumSegments> &out);

// Clamps θ to the kDofs limits. DOFs whose range is the full circle (the
// shoulders) are left alone: any angle is a valid shoulder angle, and
// retargeting already keeps them in ±180° (docs/body-model.md).
template<typename T>
void clampToLimits(Pose<T> &pose);

} // namespace pirouette::body
