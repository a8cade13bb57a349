// SPDX-License-Identifier: Apache-2.0
#pragma once

// What a trained Pirouette model holds, and nothing else: the schema of the
// model image (docs/model-image.md has the byte layout).
//
//   ModelData  host side, owning. The training pipeline fills it and
//              writeModelImage() turns it into a verified image file.
//   ModelView  runtime side, zero-copy. loadModel() mmaps an image read-only,
//              validates every count/offset/dimension and checksum, and hands
//              out Eigen::Map / std::span views straight into the mapping.
//
// All numbers are float32 (int32 for the PFSA transition table), matrices
// row-major on disk. Paper references: sec. 4.1 eq. (2) kernel, sec. 5.1
// prototypes, sec. 5.2 PFSA (Q, K, tau, gamma, s), sec. 5.4 lambda, sec. 6.1 blobs.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pirouette/body/body_model.h"
#include "pirouette/body/features.h"
#include "pirouette/common/status.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/image/buffer.h"
#include "pirouette/image/diagnostic.h"
#include "pirouette/image/mapping.h"
#include "pirouette/image/slots.h"

namespace pirouette::model {

// ---------------------------------------------------------------------------
// Compile-time maxima: the tracker sizes its buffers from the image header at
// init(), so an image above these is refused before anything is allocated.
// The rig config may lower them further (LoadOptions::limits), never raise
// them: parseModel() applies the smaller of the two. Each is at most the
// tracker's own capacity (tracker/core limits.h, static_assert in
// model_adapter.cpp), so an image that verifies is one the tracker can start.
struct ModelLimits {
	uint32_t maxLatentDim = 8;      // q
	uint32_t maxPseudoPoints = 512; // M
	uint32_t maxFeatureDim = 64;    // D
	uint32_t maxPrototypes = 128;   // K
	uint32_t maxVlmmStates = 4096;  // Q
	uint32_t maxBlobs = uint32_t(evidence::kMaxBlobs);
	uint32_t maxParticles = 4096;
	uint32_t maxDefaults = 64;
};
inline constexpr ModelLimits kCompiledLimits{};

// The range a tracker default stored in the image (DefaultRecord) must lie in;
// `--param NAME=V` on the command line is checked against the same table.
// Keys not in the table are informational and only need to be finite.
struct ParamRange {
	const char *key;
	float min, max;
	bool integer;
};
// nullptr for a key without a range.
const ParamRange *paramRange(const char *key);
// Every ranged key, in a fixed order.
std::span<const ParamRange> paramRanges();

// Physical range of the body geometry (BodyModelF, mm): every segment has a
// tip 1 mm .. kMaxSegmentMm from its origin, offsets and evaluation-joint
// offsets within kMaxSegmentMm, radii in [0, kMaxRadiusMm].
inline constexpr float kMaxSegmentMm = 3000.f;
inline constexpr float kMaxRadiusMm = 1000.f;

// Dimensions, as stored in the image header (and cross-checked against every
// section's shape at load).
struct ModelDims {
	uint32_t latentDim = 0;     // q
	uint32_t pseudoPoints = 0;  // M
	uint32_t featureDim = 0;    // D (41 for the 19-DOF body: theta 19, theta-dot 19, exp(q-dot) 3)
	uint32_t prototypes = 0;    // K, also the PFSA alphabet size
	uint32_t vlmmStates = 0;    // Q
	uint32_t dofs = 0;          // body joint angles (body::kNumDof = 19)
	uint32_t segments = 0;      // body segments / bone frames (body::kNumSegments = 15)
	uint32_t evalJoints = 0;    // evaluation joints (body::kNumEvalJoints = 15)
	uint32_t blobs = 0;         // appearance-model blobs
	uint32_t particles = 0;     // particle count the model was tuned for (a capacity)
	uint32_t vlmmMaxMemory = 0; // maximum VLMM memory L (informational; eq. 5)
	uint32_t defaults = 0;      // tracker-default key/value records

	uint32_t augmentedDim() const { return 2 * latentDim; } // [x, x-dot], sec. 5.1
};

// Kernel of eq. (2): k(xi, xj) = alphaRbf exp(-gamma/2 |xi-xj|^2) + alphaBias + delta_ij / beta.
struct KernelParams {
	float alphaRbf = 1.0f;
	float gamma = 1.0f;
	float alphaBias = 0.0f;
	float beta = 1.0f; // noise precision
};

// The body model (sec. 3) is compiled into the runtime (tracker/body): the
// image stores a copy of the compiled joint table so a model trained against
// a different table (other DOF order, axes, signs or limits) is refused, and
// the subject's geometry (body::BodyModelT flat form, mm).
struct DofRecord {
	uint32_t segment = 0; // body::Segment it rotates
	uint32_t axis = 0;    // 0 = X, 1 = Y, 2 = Z
	int32_t sign = 1;     // +1 / -1
	float minRad = 0;     // limits (rad)
	float maxRad = 0;
	char name[44] = {}; // NUL-terminated
};
static_assert(sizeof(DofRecord) == 64);

struct SegmentRecord {
	int32_t parent = -1;   // -1 for the pelvis
	int32_t firstDof = -1; // -1 if rigid
	int32_t dofCount = 0;
	char name[20] = {};
};
static_assert(sizeof(SegmentRecord) == 32);

// Blobs are stored verbatim as evidence::BlobShape (64-byte records, sec. 6.1).
using BlobRecord = evidence::BlobShape;

// A tracker default (particle count, lambda of sec. 5.4, noise scales, lost
// threshold...). Key/value so the tracker can grow parameters without a
// schema change; keys are documented in docs/model-image.md.
struct DefaultRecord {
	char key[28] = {}; // NUL-terminated, [a-z0-9_.]
	float value = 0;
};
static_assert(sizeof(DefaultRecord) == 32);

// ---------------------------------------------------------------------------
// Host side: what the training pipeline fills.
struct ModelData {
	// GP predictor (sec. 4.1, sparse with M pseudo-inputs).
	//   f(x)     = k(x, X_u) * meanWeights          (1 x D, k includes alphaBias)
	//   y(x)     = outputMean + outputScale .* f(x) (un-scaled feature vector)
	//   var(x)   = k(x,x) - k(x,X_u) * varianceMatrix * k(X_u,x)  (scaled units;
	//              k(x,x) = alphaRbf + alphaBias + 1/beta; multiply by
	//              outputScale^2 for per-feature variance)
	KernelParams kernel;
	Eigen::MatrixXf pseudoInputs;   // M x q
	Eigen::MatrixXf meanWeights;    // M x D
	Eigen::MatrixXf varianceMatrix; // M x M, symmetric (e.g. Kuu^-1 - (Kuu + beta Kuf Kfu)^-1)
	Eigen::VectorXf outputMean;     // D
	Eigen::VectorXf outputScale;    // D, > 0

	// Motion prototypes (sec. 5.1): a mixture of K Gaussians in the augmented
	// latent space [x, x-dot] (2q). The writer computes and stores the lower
	// Cholesky factors; a covariance that is not positive definite is refused.
	Eigen::VectorXf protoWeights;           // K, sum 1
	Eigen::MatrixXf protoMeans;             // K x 2q
	std::vector<Eigen::MatrixXf> protoCovs; // K matrices, 2q x 2q

	// VLMM as a PFSA (sec. 5.2): M = (Q, K, tau, gamma, s).
	Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic> tau; // Q x K, next state, -1 = no transition
	Eigen::MatrixXf gamma;                                      // Q x K, output probability, rows sum to 1
	Eigen::VectorXf initial;                                    // Q, s: initial-state distribution, sums to 1
	uint32_t vlmmMaxMemory = 0;                                 // L, informational

	// Subject geometry (the joint table itself comes from this build's
	// tracker/body) and the appearance model's blob shapes.
	body::BodyModel body = body::defaultBodyModel();
	std::vector<BlobRecord> blobs;

	// Tracker defaults; "particles" (if present) also fills ModelDims::particles.
	std::vector<DefaultRecord> defaults;
	void setDefault(const char *key, float value); // adds or replaces
};

// Provenance written into the image header.
struct WriteOptions {
	uint32_t producerVersion = 0;            // (major << 16) | (minor << 8) | patch; 0 = this build
	uint64_t createdUnixSeconds = 0;         // 0 = now; set it for reproducible images
	std::array<uint8_t, 32> sourceHash = {}; // SHA-256 of training data + config (see hashSource())
	// libsodium Ed25519 secret key (64 bytes); when set the image is signed.
	const uint8_t *secretKey = nullptr;
};

// Serialises into memory (tests, fuzz seeds). Validates ModelData first:
// shapes, finite numbers, index ranges, probabilities, positive-definite
// covariances; why says which field is wrong.
Status encodeModelImage(const ModelData &data, const WriteOptions &opts, image::ImageBuffer &out,
			image::Diagnostic *why = nullptr);
// Writes path via path.tmp + fsync + rename (+ fsync of the directory):
// a crash leaves either the old file or the complete new one.
Status writeModelImage(const ModelData &data, const std::string &path, const WriteOptions &opts = {},
		       image::Diagnostic *why = nullptr);

// A small, valid, untrained model (q = 2, M pseudo-points, K = 2, Q = 3,
// 3 blobs): for tests, fuzz seeds and `pirouette model example`, never for
// tracking anyone.
ModelData exampleModel(int pseudoPoints = 4);

// Incremental SHA-256 for WriteOptions::sourceHash: feed every training file
// and the training config, in a fixed order.
class SourceHasher
{
public:
	SourceHasher();
	void update(const void *data, size_t size);
	// false (and why) if the file cannot be read
	bool updateFile(const std::string &path, std::string *why = nullptr);
	std::array<uint8_t, 32> finish();

private:
	alignas(16) unsigned char state_[128]; // crypto_hash_sha256_state
};

// ---------------------------------------------------------------------------
// Runtime side: views into a validated image. Valid while the owning
// LoadedModel (or the caller's buffer for parseModel) lives.
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixXi = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMatrixMap = Eigen::Map<const RowMatrixXf>;
using ConstIntMatrixMap = Eigen::Map<const RowMatrixXi>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;
using ConstRowVectorMap = Eigen::Map<const Eigen::RowVectorXf>;

struct ImageInfo {
	uint32_t formatVersion = 0;
	uint32_t schemaVersion = 0;
	uint32_t producerVersion = 0;
	uint64_t createdUnixSeconds = 0;
	std::array<uint8_t, 32> sourceHash = {};
	std::array<uint8_t, 32> imageSha256 = {};
	bool isSigned = false;         // carries an Ed25519 signature
	bool signatureChecked = false; // ...and it was verified against the configured key
	uint64_t sizeBytes = 0;
};

struct LoadOptions {
	// Ed25519 public key (32 bytes, libsodium). When set, unsigned or
	// wrongly signed images are refused.
	const uint8_t *publicKey = nullptr;
	// Capacities (compile-time maxima, possibly lowered from the rig config).
	ModelLimits limits = kCompiledLimits;
	// Bytes after the image are accepted (set automatically for block
	// devices, whose partition is larger than the image).
	bool allowTrailingBytes = false;
};

class ModelView
{
public:
	const ModelDims &dims() const { return dims_; }
	const ImageInfo &info() const { return info_; }
	const KernelParams &kernel() const { return kernel_; }

	ConstMatrixMap pseudoInputs() const
	{
		return { pseudoInputs_, Eigen::Index(dims_.pseudoPoints), Eigen::Index(dims_.latentDim) };
	} // M x q
	ConstMatrixMap meanWeights() const
	{
		return { meanWeights_, Eigen::Index(dims_.pseudoPoints), Eigen::Index(dims_.featureDim) };
	} // M x D
	ConstMatrixMap varianceMatrix() const
	{
		return { varianceMatrix_, Eigen::Index(dims_.pseudoPoints), Eigen::Index(dims_.pseudoPoints) };
	} // M x M
	ConstVectorMap outputMean() const { return { outputMean_, Eigen::Index(dims_.featureDim) }; }
	ConstVectorMap outputScale() const { return { outputScale_, Eigen::Index(dims_.featureDim) }; }

	ConstVectorMap protoWeights() const { return { protoWeights_, Eigen::Index(dims_.prototypes) }; }
	ConstMatrixMap protoMeans() const
	{
		return { protoMeans_, Eigen::Index(dims_.prototypes), Eigen::Index(dims_.augmentedDim()) };
	} // K x 2q
	ConstMatrixMap protoCov(uint32_t k) const
	{
		return { protoCovs_ + size_t(k) * aug2(), Eigen::Index(dims_.augmentedDim()),
			 Eigen::Index(dims_.augmentedDim()) };
	}
	ConstMatrixMap protoChol(uint32_t k) const
	{
		return { protoChols_ + size_t(k) * aug2(), Eigen::Index(dims_.augmentedDim()),
			 Eigen::Index(dims_.augmentedDim()) };
	} // lower, L L^T = cov

	ConstIntMatrixMap tau() const
	{
		return { tau_, Eigen::Index(dims_.vlmmStates), Eigen::Index(dims_.prototypes) };
	} // Q x K, -1 = none
	ConstMatrixMap gamma() const
	{
		return { gamma_, Eigen::Index(dims_.vlmmStates), Eigen::Index(dims_.prototypes) };
	}                                                                                       // Q x K
	ConstVectorMap initial() const { return { initial_, Eigen::Index(dims_.vlmmStates) }; } // s, Q

	std::span<const DofRecord> dofs() const { return { dofs_, dims_.dofs }; }
	std::span<const SegmentRecord> segments() const { return { segments_, dims_.segments }; }
	std::span<const float, body::BodyModelF::kFlatSize> bodyFlat() const
	{
		return std::span<const float, body::BodyModelF::kFlatSize>(bodyFlat_, body::BodyModelF::kFlatSize);
	}
	body::BodyModelF body() const; // copy of the subject geometry (init time)
	std::span<const BlobRecord> blobs() const { return { blobs_, dims_.blobs }; }
	std::span<const DefaultRecord> defaults() const { return { defaults_, dims_.defaults }; }
	// The default named key, or fallback when the image does not set it.
	float param(const char *key, float fallback) const;
	bool hasParam(const char *key) const;

	bool isValid() const { return pseudoInputs_ != nullptr; }

private:
	friend Status parseModel(std::span<const uint8_t>, const LoadOptions &, ModelView &, image::Diagnostic *);
	size_t aug2() const { return size_t(dims_.augmentedDim()) * dims_.augmentedDim(); }

	ModelDims dims_;
	ImageInfo info_;
	KernelParams kernel_;
	const float *pseudoInputs_ = nullptr;
	const float *meanWeights_ = nullptr;
	const float *varianceMatrix_ = nullptr;
	const float *outputMean_ = nullptr;
	const float *outputScale_ = nullptr;
	const float *protoWeights_ = nullptr;
	const float *protoMeans_ = nullptr;
	const float *protoCovs_ = nullptr;
	const float *protoChols_ = nullptr;
	const int32_t *tau_ = nullptr;
	const float *gamma_ = nullptr;
	const float *initial_ = nullptr;
	const DofRecord *dofs_ = nullptr;
	const SegmentRecord *segments_ = nullptr;
	const float *bodyFlat_ = nullptr;
	const BlobRecord *blobs_ = nullptr;
	const DefaultRecord *defaults_ = nullptr;
};

// Validates bytes (header, section table, per-section CRC32C, whole-image
// SHA-256, signature, then the schema: shapes vs header dims, limits, index
// ranges, finite numbers, probabilities) and points out into them. Zero copy:
// out is valid while bytes are. bytes.data() must be image::kImageAlign-aligned
// (a mapping or an image::ImageBuffer is; a misaligned buffer is refused).
Status parseModel(std::span<const uint8_t> bytes, const LoadOptions &opts, ModelView &out,
		  image::Diagnostic *why = nullptr);

// A model image mapped read-only from a file or a flash partition (block
// device). Owns the mapping; move-only.
class LoadedModel
{
public:
	const ModelView &view() const { return view_; }
	bool isLoaded() const { return view_.isValid(); }
	const std::string &path() const { return path_; }
	void reset();

private:
	friend Status loadModel(const char *, const LoadOptions &, LoadedModel &, image::Diagnostic *);
	friend Status loadModelFromSlots(const char *, const char *, const LoadOptions &, LoadedModel &,
					 image::SlotReport *);
	image::Mapping mapping_;
	ModelView view_;
	std::string path_;
};

Status loadModel(const char *path, const LoadOptions &opts, LoadedModel &out, image::Diagnostic *why = nullptr);

// A/B slots: loads the newest valid (and, with a public key, correctly
// signed) image of the two; falls back to the other when one is corrupt,
// empty or half-written. report says which slot is used and why.
Status loadModelFromSlots(const char *slotA, const char *slotB, const LoadOptions &opts, LoadedModel &out,
			  image::SlotReport *report = nullptr);

// The full model validation as an A/B slot validator, for image::installImage
// (`pirouette model install`). opts must outlive the validator.
image::SlotValidator slotValidator(const LoadOptions &opts);

} // namespace pirouette::model
