// SPDX-License-Identifier: Apache-2.0
#pragma once

// Section ids and header dimension slots of the model schema "PMDL" v1
// (docs/model-image.md). The container (image/) knows nothing of these.

#include <cstdint>

#include "pirouette/image/format.h"

namespace pirouette::model {

constexpr uint32_t kSchemaId = image::fourcc("PMDL");
constexpr uint32_t kSchemaVersion = 1;

// Index into ImageHeader::dims.
enum Dim : uint32_t {
	kDimLatent = 0,    // q
	kDimPseudo = 1,    // M
	kDimFeature = 2,   // D
	kDimPrototypes = 3, // K
	kDimStates = 4,    // Q
	kDimJoints = 5,
	kDimBlobs = 6,
	kDimParticles = 7,
	kDimVlmmMemory = 8,
	kDimDefaults = 9,
	kDimUsed = 10, // dims[10..31] must be zero in v1
};

// Sections, in the order the writer lays them out.
constexpr uint32_t kSecKernel = image::fourcc("GKRN");      // F32 1 x 4: alphaRbf, gamma, alphaBias, beta
constexpr uint32_t kSecPseudoInputs = image::fourcc("GPXU"); // F32 M x q
constexpr uint32_t kSecMeanWeights = image::fourcc("GPMW");  // F32 M x D
constexpr uint32_t kSecVarMatrix = image::fourcc("GPVM");    // F32 M x M
constexpr uint32_t kSecOutMean = image::fourcc("GPYM");      // F32 1 x D
constexpr uint32_t kSecOutScale = image::fourcc("GPYS");     // F32 1 x D
constexpr uint32_t kSecProtoWeights = image::fourcc("PRWT"); // F32 1 x K
constexpr uint32_t kSecProtoMeans = image::fourcc("PRMU");   // F32 K x 2q
constexpr uint32_t kSecProtoCovs = image::fourcc("PRCV");    // F32 K x (2q)^2, each row-major 2q x 2q
constexpr uint32_t kSecProtoChols = image::fourcc("PRCH");   // F32 K x (2q)^2, lower Cholesky factors
constexpr uint32_t kSecTau = image::fourcc("VTAU");          // I32 Q x K
constexpr uint32_t kSecGamma = image::fourcc("VGAM");        // F32 Q x K
constexpr uint32_t kSecInitial = image::fourcc("VINI");      // F32 1 x Q
constexpr uint32_t kSecJoints = image::fourcc("BJNT");       // U8 joints x 128 (JointRecord)
constexpr uint32_t kSecBlobs = image::fourcc("BBLB");        // U8 blobs x 128 (BlobRecord)
constexpr uint32_t kSecDefaults = image::fourcc("TDEF");     // U8 defaults x 32 (DefaultRecord)

// Tolerances the loader applies to numbers that must sum to one or match
// their factors; float32 round-off of a double-precision training run stays
// well inside them.
constexpr float kProbabilityTolerance = 1e-3f;
constexpr float kSymmetryTolerance = 1e-4f; // relative to the largest entry
constexpr float kCholeskyTolerance = 1e-3f; // relative to the largest entry

} // namespace pirouette::model
