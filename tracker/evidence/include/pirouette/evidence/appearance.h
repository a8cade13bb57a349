// SPDX-License-Identifier: Apache-2.0
#pragma once

// The appearance model of paper §6.1: a mixture of non-overlapping Gaussian
// blobs attached to the bones of the body model. Each blob is a distribution
// over 3-D position (mean and covariance given in its bone's frame) and colour.
// The same type describes a particle's predicted appearance (generate() from a
// pose) and the image evidence (the blob fit to the voxels, see evidence.h),
// so the particle filter compares two BlobMixtures blob by blob (eqs. (6)-(7)).
//
// Units: positions in mm in the world frame of the rig (Y up, floor Y = 0);
// colours linear RGB in [0, 1].

#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "pirouette/common/status.h"

namespace pirouette::evidence {

// Compile-time maxima; init() checks the model against them.
inline constexpr int kMaxBlobs = 32;
inline constexpr int kMaxBones = 48;

// World pose of one bone: p_world = rotation * p_bone + origin (mm).
// The body model's float FK fills one per bone (see appearance_body.h when the
// body model is available; any FK giving a rotation and an origin will do).
struct BoneFrame {
	Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
	Eigen::Vector3f origin = Eigen::Vector3f::Zero();
};

// One blob as stored in the model image: plain little-endian floats, 64 bytes,
// no pointers, so the image engineer can store an array of these verbatim.
struct BlobShape {
	int32_t bone = 0;        // index into the bone-frame array
	float mean[3] = {};      // mm, in the bone's frame
	float cov[6] = {};       // mm², bone frame, upper triangle xx xy xz yy yz zz
	float colour[3] = {};    // default RGB in [0, 1] (learnt at start-up)
	float colourVar = 0.01f; // isotropic colour variance, [0, 1]² units
	float weight = 0.f;      // mixture weight α_i (all blobs sum to 1)
	uint32_t reserved = 0;   // keep 64 bytes; must be 0
};
static_assert(sizeof(BlobShape) == 64, "BlobShape is a model-image record");

// A blob mixture in the world frame. Fixed capacity, no allocation. Blob i of
// a generated mixture and blob i of the image evidence describe the same body
// part (non-overlapping clusters, eq. (6)).
struct BlobMixture {
	int count = 0;
	std::array<Eigen::Vector3f, kMaxBlobs> mean;   // mm, world frame
	std::array<Eigen::Matrix3f, kMaxBlobs> cov;    // mm², world frame, SPD
	std::array<Eigen::Matrix3f, kMaxBlobs> covInv; // cov⁻¹ (kept for eq. (7))
	std::array<float, kMaxBlobs> logDet;           // ln |cov|
	std::array<Eigen::Vector3f, kMaxBlobs> colour; // RGB in [0, 1]
	std::array<float, kMaxBlobs> colourVar;        // isotropic colour variance
	std::array<float, kMaxBlobs> weight;           // α_i / β_i, sum to 1
	std::array<int16_t, kMaxBlobs> bone;           // bone each blob belongs to
	std::array<Eigen::Vector3f, kMaxBlobs> origin; // world origin of that bone (joint position), mm

	// Recomputes covInv and logDet of blob i from cov (closed-form 3x3).
	void refresh(int i);
};

// Validates shapes against the capacities: count <= kMaxBlobs, bones in
// [0, boneCount), boneCount <= kMaxBones, covariances SPD, weights > 0.
Status validateShapes(std::span<const BlobShape> shapes, int boneCount);

// §6.1: the appearance of one pose. Writes shapes.size() blobs into `out`:
// mean = R μ_b + o, cov = R Σ_b Rᵀ, origin = o, colour/weight copied. Allocation-free.
// The caller validated the shapes once (validateShapes / AppearanceModel::init).
void generate(std::span<const BlobShape> shapes, std::span<const BoneFrame> bones, BlobMixture &out);

// The shapes of one subject plus their learnt colours. init() copies the
// shapes (at most kMaxBlobs), so a model image view may be released after it.
class AppearanceModel
{
public:
	Status init(std::span<const BlobShape> shapes, int boneCount);

	int blobCount() const { return count_; }
	int boneCount() const { return boneCount_; }
	std::span<const BlobShape> shapes() const { return { shapes_.data(), size_t(count_) }; }

	// Same as the free generate() with the model's shapes (and learnt colours).
	void generate(std::span<const BoneFrame> bones, BlobMixture &out) const;

	// The subject's colours are learnt from the first tracked frames and then
	// follow slowly: colour_i += rate * (fitted_i - colour_i), for blobs the fit
	// supported (fitted.weight > 0); colourVar likewise. rate in (0, 1].
	// Before learning, give the shapes a large colourVar (e.g. 1): the fit
	// then effectively ignores colour.
	void updateColours(const BlobMixture &fitted, float rate);

	// Replaces the geometry (bone, mean, covariance, weight) of every blob,
	// e.g. with the visitor's calibrated sizes, and keeps the learnt colours.
	// Same blob count as init(); validated like init(). Allocation-free.
	Status setGeometry(std::span<const BlobShape> shapes);

private:
	std::array<BlobShape, kMaxBlobs> shapes_{};
	int count_ = 0;
	int boneCount_ = 0;
};

} // namespace pirouette::evidence
