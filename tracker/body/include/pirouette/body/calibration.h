// SPDX-License-Identifier: Apache-2.0
#pragma once

// Visitor calibration: the subject's segment lengths, estimated while
// tracking from where the image evidence puts the body parts.
//
// The body model of a trained tracker is the training subject's; a visitor's
// bones are longer or shorter, so even a perfect pose puts every blob and
// joint of the model off the visitor's (and the particles are scored with
// the wrong body, eq. (6)). The calibrator stretches the body by factors k_g
// shared by symmetric groups (both thighs, both forearms, ...): offsets by
// k_{o(s)}, tips, blobs and evaluation joints on s by k_{t(s)}
// (kOffsetScaleGroup, kTipScaleGroup, scaledBody()). For a tracked pose (its rotations)
// every blob centre is then linear in k:
//   μ_i = p + Σ_{a on the chain to s} k_{o(a)} R_{parent a} offset_a
//           + k_{t(s)} R_s b_i = p + A_i k,
// with p the pelvis position. The tracked poses are themselves off (they
// were tracked with the wrong body, and the particle estimate is no fit to
// the blobs), so solve() alternates: refine each stored frame's pose to the
// observed centres with the current lengths (Gauss-Newton on the 19 angles,
// root position and orientation, pulled towards the tracked pose), then the
// lengths by linear least squares with p eliminated per frame (centred), a
// ridge towards k = 1. Fixed size, allocation-free, no exceptions.

#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "pirouette/body/body_model.h"
#include "pirouette/common/status.h"

namespace pirouette::body {

// Length groups (left and right share one factor). A group scales the
// segment extents (tips, the blobs and evaluation joints on the segment) of
// kTipScaleGroup and the parent-to-child offsets of kOffsetScaleGroup: the
// trunk group scales the whole spine (pelvis to torso origin, torso to neck
// and to the shoulders), so subjects whose mocap splits the spine differently
// between pelvis and torso segments still differ by one factor there.
enum ScaleGroup : uint8_t {
	GPelvis = 0, // hip offsets (width and drop), the pelvis blob
	GTorso,      // pelvis to neck base and shoulders
	GHead,
	GUpperArm,
	GForearm,
	GHand,
	GThigh,
	GShin,
	GFoot,
};
inline constexpr int kNumScaleGroups = 9;
// Group of segment s's own extent (tip, blobs, evaluation joints on s).
inline constexpr std::array<uint8_t, kNumSegments> kTipScaleGroup{ {
	GPelvis,
	GTorso,
	GHead,
	GUpperArm,
	GForearm,
	GHand,
	GUpperArm,
	GForearm,
	GHand,
	GThigh,
	GShin,
	GFoot,
	GThigh,
	GShin,
	GFoot,
} };
// Group of segment s's offset in its parent's frame (pelvis: unused).
inline constexpr std::array<uint8_t, kNumSegments> kOffsetScaleGroup{ {
	GPelvis,
	GTorso,
	GTorso,
	GTorso,
	GUpperArm,
	GForearm,
	GTorso,
	GUpperArm,
	GForearm,
	GPelvis,
	GThigh,
	GShin,
	GPelvis,
	GThigh,
	GShin,
} };
inline constexpr std::array<const char *, kNumScaleGroups> kScaleGroupNames{ {
	"pelvis",
	"torso",
	"head",
	"upper_arm",
	"forearm",
	"hand",
	"thigh",
	"shin",
	"foot",
} };

using Scales = std::array<float, kNumScaleGroups>;

// base with tips and offsets stretched by their groups' factors (see above).
BodyModelF scaledBody(const BodyModelF &base, const Scales &k);

// Length of a group in a body (mm), left side: the offsets it scales (thigh:
// knee in the thigh's frame = hip to knee; torso: pelvis origin to the neck
// base; pelvis: pelvis origin to the hip) or the tip where it scales no
// offset (head, hand, foot). For comparing a calibrated body with a subject's.
float groupLength(const BodyModelF &body, int group);

// One blob the calibrator observes: the segment it is on and its centre in
// that segment's frame (BlobShape::bone, BlobShape::mean), mm.
struct CalibrationAnchor {
	int segment = 0;
	Eigen::Vector3f mean = Eigen::Vector3f::Zero();
};

struct CalibrationConfig {
	// Ridge towards k = 1, in mm² per group and accumulated frame-blob: the
	// prior of a factor is worth this many mm² of squared residual per
	// observation. Keeps groups the poses do not constrain at 1.
	float ridgeMm2 = 400.f;
	float minScale = 0.8f; // solve() clamps k to [minScale, maxScale]
	float maxScale = 1.25f;
	int alternations = 4;            // pose refinement + length solve rounds
	int poseIterations = 0;          // Gauss-Newton steps per frame and round (0: poses as tracked)
	float posePriorMmPerRad = 100.f; // pull of the tracked angles: 1 rad costs this many mm
};

class BodyCalibrator
{
public:
	inline static constexpr int kMaxAnchors = 32;
	inline static constexpr int kMaxFrames = 64;

	// body: the body the poses passed to addFrame are tracked with.
	Status init(const BodyModelF &body, std::span<const CalibrationAnchor> anchors,
		    const CalibrationConfig &config = {});
	void reset(); // forget the frames (keep body and anchors)
	void setBody(const BodyModelF &body) { body_ = body; }

	// One frame: the tracked pose and the observed blob centres (world mm,
	// anchors' order); weight[i] 0 leaves blob i out (e.g. a blob the fit
	// found no support for). Needs at least two weighted blobs. Frames
	// beyond kMaxFrames are ignored.
	void addFrame(const Pose<float> &pose, std::span<const Eigen::Vector3f> observed,
		      std::span<const float> weight);

	// Factors relative to the body given to init/setBody. False before any
	// frame. Refines the stored poses in place.
	bool solve(Scales &k);
	// RMS residual (mm) of the observations at factors k and the stored
	// (after solve(): refined) poses.
	float rmsResidual(const Scales &k) const;

	int frames() const { return frames_; }

private:
	using MatG = Eigen::Matrix<double, kNumScaleGroups, kNumScaleGroups>;
	using VecG = Eigen::Matrix<double, kNumScaleGroups, 1>;
	struct Frame {
		Pose<float> tracked;
		Pose<float> pose; // refined
		std::array<Eigen::Vector3f, kMaxAnchors> observed;
		std::array<float, kMaxAnchors> weight;
	};
	void accumulate(const Frame &f);
	void refinePose(Frame &f, const BodyModelF &body) const;

	std::array<Frame, kMaxFrames> stored_{};

	BodyModelF body_{};
	CalibrationConfig config_{};
	std::array<CalibrationAnchor, kMaxAnchors> anchors_{};
	int anchorCount_ = 0;
	MatG ata_ = MatG::Zero();
	VecG atb_ = VecG::Zero();
	double btb_ = 0.0;
	double observations_ = 0.0; // weighted blob count
	int frames_ = 0;
};

} // namespace pirouette::body
