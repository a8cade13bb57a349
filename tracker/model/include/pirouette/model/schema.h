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
	kDimLatent = 0,     // q
	kDimPseudo = 1,     // M
	kDimFeature = 2,    // D
	kDimPrototypes = 3, // K
	kDimStates = 4,     // Q
	kDimDofs = 5,
	kDimSegments = 6,
	kDimEvalJoints = 7,
	kDimBlobs = 8,
	kDimParticles = 9,
	kDimVlmmMemory = 10,
	kDimDefaults = 11,
	kDimUsed = 12, // dims[12..31] must be zero in v1
};

// Sections, in the order the writer lays them out.
constexpr uint32_t kSecKernel = image::fourcc("GKRN");       // F32 1 x 4: alphaRbf, gamma, alphaBias, beta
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
constexpr uint32_t kSecDofs = image::fourcc("BDOF");         // U8 dofs x 64 (DofRecord)
constexpr uint32_t kSecSegments = image::fourcc("BSEG");     // U8 segments x 32 (SegmentRecord)
constexpr uint32_t kSecBodyGeometry = image::fourcc("BGEO"); // F32 1 x 150 (body::BodyModelF flat)
constexpr uint32_t kSecBlobs = image::fourcc("BBLB");        // U8 blobs x 64 (evidence::BlobShape)
constexpr uint32_t kSecDefaults = image::fourcc("TDEF");     // U8 defaults x 32 (DefaultRecord)

// Tolerances the loader applies to numbers that must sum to one or match
// their factors; float32 round-off of a double-precision training run stays
// well inside them.
constexpr float kProbabilityTolerance = 1e-3f;
constexpr float kSymmetryTolerance = 1e-4f; // relative to the largest entry
constexpr float kCholeskyTolerance = 1e-3f; // relative to the largest entry

} // namespace pirouette::model
