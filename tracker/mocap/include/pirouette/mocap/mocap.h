// SPDX-License-Identifier: Apache-2.0
#pragma once

// Host-only motion-capture tools (tracker_mocap): BVH and Acclaim ASF/AMC
// readers giving one Skeleton + motion type (Clip), retargeting onto the
// 19-DOF body model of paper §3 (pirouette/body), resampling, BVH writer.
//
// Errors: the readers throw mocap::ParseError whose what() is
// "<file>:<line>: <what was expected>"; they never crash, hang or return
// garbage on malformed input (fuzzed, see tests/tracker/mocap).
//
// Units and frames: every length is mm in the world frame (Y up, floor
// Y ≈ 0). ASF lengths are scaled by `:units length` (1 unit = 25.4/length
// mm, CMU: 56.444 mm); BVH has no unit field, see LoadOptions::bvhUnitMm.

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pirouette/body/body.h"

namespace pirouette::mocap {

class ParseError : public std::runtime_error
{
public:
	ParseError(const std::string &file, int line, const std::string &what);
	const std::string &file() const { return file_; }
	int line() const { return line_; } // 1-based; 0 when the file as a whole is wrong
private:
	std::string file_;
	int line_;
};

enum class Channel : uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

// One joint of the source skeleton, BVH-style: the joint sits at
// parent position + parent global rotation * offset and its local rotation
// turns everything below it. An ASF bone becomes the joint at its start
// point; bone ends without children become end sites.
struct SkeletonJoint {
	std::string name;                  // BVH joint / ASF bone name; "<parent>_end" for end sites
	int parent = -1;                   // index, parents before children; -1 = root
	Eigen::Vector3d offset{ 0, 0, 0 }; // mm, in the parent's rest frame
	bool endSite = false;
	std::vector<Channel> channels; // BVH channel layout (ASF: empty)
};

struct Skeleton {
	std::vector<SkeletonJoint> joints;       // [0] is the root
	int find(const std::string &name) const; // -1 if absent
	int childEndSite(int joint) const;       // the end site below `joint`, or -1
};

// A motion: per frame the root position and every joint's local rotation
// (rest-relative: identity = rest pose; rest frames are world-aligned).
struct Clip {
	std::string path;         // the motion file (BVH or AMC)
	std::string skeletonPath; // ASF for AMC clips, else = path
	std::string format;       // "bvh" or "amc"
	Skeleton skeleton;
	double fps = 120.0;
	int frames = 0;
	double unitMm = 1.0;                      // mm per source length unit (applied already)
	std::vector<Eigen::Vector3d> rootPos;     // [frames], mm
	std::vector<Eigen::Quaterniond> rotation; // [frames * joints], local

	int jointCount() const { return int(skeleton.joints.size()); }
	const Eigen::Quaterniond &rot(int frame, int joint) const
	{
		return rotation[size_t(frame) * skeleton.joints.size() + size_t(joint)];
	}
	Eigen::Quaterniond &rot(int frame, int joint)
	{
		return rotation[size_t(frame) * skeleton.joints.size() + size_t(joint)];
	}
	double durationS() const { return fps > 0 ? frames / fps : 0.0; }
};

struct LoadOptions {
	// mm per BVH unit; 0 = guess from the skeleton height (CMU/cgspeed units
	// of 56.444 mm, inches, cm, m or mm; the guess is written to Clip::unitMm).
	double bvhUnitMm = 0.0;
	// Hard limits against absurd files (checked before allocating).
	int maxJoints = 512;
	int maxFrames = 2'000'000;
};

Clip loadBvh(const std::string &path, const LoadOptions &opt = {});
Clip loadAsfAmc(const std::string &asfPath, const std::string &amcPath, const LoadOptions &opt = {});
// A BVH file, or an AMC file with its ASF (asfPath required for .amc).
Clip loadClip(const std::string &path, const std::string &asfPath = "", const LoadOptions &opt = {});
// In-memory variants (tests, fuzzing). `name` is used in error messages.
Clip parseBvh(const std::string &text, const std::string &name, const LoadOptions &opt = {});
Clip parseAsfAmc(const std::string &asfText, const std::string &asfName, const std::string &amcText,
		 const std::string &amcName, const LoadOptions &opt = {});

// Source-skeleton FK: world position of every joint at `frame`, mm.
void sourcePositions(const Clip &clip, int frame, std::vector<Eigen::Vector3d> &pos);
// ... and the global rotations.
void sourceGlobals(const Clip &clip, int frame, std::vector<Eigen::Vector3d> &pos,
		   std::vector<Eigen::Quaterniond> &rot);

// The source joint standing for each evaluation joint (by CMU, MotionBuilder
// or 3ds Max names; see docs/mocap.md), -1 where the skeleton has none.
std::array<int, body::kNumEvalJoints> mapEvalJoints(const Skeleton &skel);

struct Retargeted {
	body::BodyModel model;                 // this subject's geometry
	std::vector<body::Pose<double>> poses; // one per source frame, θ by jointAngles
	double fps = 0;                        // = source fps
	// Residual: distance between source eval joints and model FK eval joints.
	double residualMeanMm = 0;
	double residualMaxMm = 0;
	std::array<double, body::kNumEvalJoints> jointMeanMm{}; // per eval joint
	std::array<double, body::kNumEvalJoints> jointMaxMm{};
	std::vector<std::array<Eigen::Vector3d, body::kNumEvalJoints>> sourceJoints; // [frames]
};

// Retargets a clip onto the 19-DOF model: segment orientations from the
// source joints' rotations, Euler decomposition into the kDofs chains,
// hinge axes estimated from the motion, and a least-squares fit of the
// subject's segment offsets. Throws std::runtime_error naming the missing
// joint if the skeleton lacks one of the 15 evaluation joints.
Retargeted retarget(const Clip &clip);

// θ of a 3-DOF joint (spine, shoulders, hips) from the segment's rotation
// relative to its parent, R = R_a(θ_a) R_b(θ_b) R_c(θ_c) along its kDofs chain:
// of the equivalent Euler solutions (two branches, 2π shifts) the one inside
// the joint limits; between branches both inside (shoulders) the one with
// |θ_b| ≤ π/2. So θ is a function of the rotation, not of the path, and no
// DOF winds up turns. Where no solution is inside the limits, each angle is
// the one nearest its limits and the branch the one nearer `prev`. At gimbal lock (θ_b =
// ±π/2, where only θ_a ± θ_c is defined) the change since `prev` is split
// equally between θ_a and θ_c (minimum-norm step). Writes the segment's three
// θ; reads `prev` (the previous frame) for them. Throws std::invalid_argument
// for a segment without 3 DOFs.
void jointAngles(body::Segment segment, const Eigen::Matrix3d &local, const std::array<double, body::kNumDof> &prev,
		 std::array<double, body::kNumDof> &theta);
// R = product of the segment's DOF rotations (the inverse of jointAngles).
Eigen::Matrix3d jointRotation(body::Segment segment, const std::array<double, body::kNumDof> &theta);
// A hinge (1-DOF) angle's 2π-equivalent inside the DOF's limits, or the one
// nearest them (nearest `prev` if several).
double hingeIntoLimits(int dof, double angle, double prev);

// Resampling of a pose sequence: each 3-DOF joint's rotation and the root
// orientation by slerp (then θ by jointAngles), hinges along the shorter arc,
// root position linear. Output frame k is at time k / fpsOut; the last output
// frame is at or before the last input frame.
std::vector<body::Pose<double>> resample(const std::vector<body::Pose<double>> &poses, double fpsIn, double fpsOut);

// Per-DOF range of θ and largest |θ_i − θ_{i−1}| of a pose sequence (rad; the
// step is per frame at the sequence's rate), and the largest step taken the
// short way round (wrapped into (−π, π], as θ̇ in the features): the check for
// Euler flips and winding in retargeted clips (docs/body-model.md,
// `pirouette mocap info --angles`).
struct ThetaStats {
	std::array<double, body::kNumDof> min{}, max{}, maxStep{}, maxWrappedStep{};
};
ThetaStats thetaStats(const std::vector<body::Pose<double>> &poses);

// Writes a 19-DOF motion as BVH (HIERARCHY of the 15 segments, Zrotation
// Xrotation Yrotation channels, mm). loadBvh() round-trips it; Blender and
// other standard readers import it. Writes <path>.tmp then renames.
void writeBvh(const std::string &path, const body::BodyModel &model, const std::vector<body::Pose<double>> &poses,
	      double fps);
std::string bvhText(const body::BodyModel &model, const std::vector<body::Pose<double>> &poses, double fps);

// Writes `text` to <path>.tmp and renames it to path, so a failure never
// leaves a half-written file; throws std::runtime_error naming the path.
void writeFileAtomically(const std::string &path, const std::string &text);

// Features y (paper §3, per-second rates, see body/features.h) of a pose
// sequence: row i from poses i-1, i; row 0 uses pose 0 twice (zero velocity).
std::vector<std::array<double, body::kNumFeatures>> sequenceFeatures(const std::vector<body::Pose<double>> &poses,
								     double fps);

} // namespace pirouette::mocap
