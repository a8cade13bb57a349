// SPDX-License-Identifier: Apache-2.0
#pragma once

// Composition helper shared by the roots and the CLI: loads a model image and
// builds the requested tracker (ours or one of §7's baselines) on it.

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pirouette/body/body_model.h"
#include "pirouette/core/baselines.h"
#include "pirouette/core/model_adapter.h"
#include "pirouette/core/particle_filter.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/model/model.h"

namespace pirouette::firmware {

enum class TrackerKind : uint8_t { Ours, LatentFomm, PoseVlmm, Annealed };
// "ours" (latent + VLMM), "fomm" (latent + first-order), "pose-vlmm", "apf".
bool parseTrackerKind(const char *name, TrackerKind &out);
const char *trackerKindName(TrackerKind k);

struct TrackerOptions {
	TrackerKind kind = TrackerKind::Ours;
	int particles = 0; // 0: the model's default (or 500)
	uint64_t seed = 1;
	int apfLayers = 5;
	// Overrides of the model image's tracker parameters, by their image
	// names (lambda, root_pos_sigma_mm, root_rot_sigma_rad,
	// weight_power, switch_keep_gate), of the local refinement
	// (refine_particles, refine_iterations, refine_step,
	// refine_latent_scale; core::RefineConfig) and of the likelihood
	// (blob_weight_exponent; core::BlobScorerConfig): `--param name=value`
	// on the CLI (the particle count has its own option, `particles`).
	std::vector<std::pair<std::string, float>> params;
};

// Parses `name=value` into opts.params; false with a message naming the
// accepted names or the bad value.
bool parseTrackerParam(const char *text, TrackerOptions &opts, std::string *error);

struct TrackerBundle {
	model::LoadedModel loaded;
	core::LatentModel latent;
	core::FirstOrderModel fomm;
	body::BodyModelF body;
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes{};
	int blobCount = 0;
	core::LatentParticleFilter latentFilter;
	core::PoseSpaceVlmmFilter poseFilter;
	core::AnnealedParticleFilter apf;
	core::PoseTracker *tracker = nullptr;
	// The likelihood's settings from the image and the overrides; the
	// caller hands them to the pipeline (PipelineConfig::scorer).
	core::BlobScorerConfig scorer{};

	// Loads the image (path), builds the tracker. error: a readable reason.
	Status build(const std::string &modelPath, float trackingFps, const TrackerOptions &opts, std::string *error);
	// Builds the tracker on `loaded`, already loaded (and checked) by the
	// caller: the image the signature was verified on is the one tracked.
	Status buildLoaded(float trackingFps, const TrackerOptions &opts, std::string *error);
	std::span<const evidence::BlobShape> blobShapes() const { return { shapes.data(), size_t(blobCount) }; }
};

} // namespace pirouette::firmware
