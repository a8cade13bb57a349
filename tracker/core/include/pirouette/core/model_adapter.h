// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <span>

#include "pirouette/body/body_model.h"
#include "pirouette/core/blob_scorer.h"
#include "pirouette/core/latent_model.h"
#include "pirouette/core/particle_filter.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/model/model.h"

namespace pirouette::core {

// From the model image (tracker/model's ModelView, zero-copy) to what the
// core runs on. The LatentModel points into the view: the LoadedModel must
// outlive the filter.
//
// Tracker-default keys read from the image (docs/model-image.md lists them;
// all optional):
//   features_per_frame          1 when exp(q_dot) is per frame; 0 (default)
//                               when per second (the body library's
//                               convention, features.h): then one frame's
//                               rotation vector is value / trackingFps.
//   latent_velocity_per_second  1 when the prototypes' x_dot is per second
//                               (then scaled by 1/trackingFps), 0 (default)
//                               when per frame, as §5.4 writes it.
//   particles, lambda, root_pos_sigma_mm, root_rot_sigma_rad, weight_power,
//   switch_keep_gate, refine_particles, refine_iterations, refine_step,
//   refine_latent_scale         FilterConfig fields (filterConfigFromView).
//   blob_weight_exponent        BlobScorerConfig::blobWeightExponent
//                               (scorerConfigFromView).
Status latentModelFromView(const model::ModelView &view, float trackingFps, LatentModel &out);

// Overrides the FilterConfig fields the image sets (keys above).
void filterConfigFromView(const model::ModelView &view, FilterConfig &config);
// Overrides the BlobScorerConfig fields the image sets (keys above).
void scorerConfigFromView(const model::ModelView &view, BlobScorerConfig &config);

// The appearance blobs of the image (the schema stores evidence::BlobShape
// records verbatim; the subject's body is ModelView::body()). Returns the
// number copied, or -1 when out is too small.
int blobShapesFromView(const model::ModelView &view, std::span<evidence::BlobShape> out);

// Fallback appearance when the image carries no blobs: one blob per body
// segment with extent, centred half way to the segment's tip, elongated along
// it (sigma = |tip| / 4 along, radius / 2 across), equal weights; colours
// neutral grey with a wide variance (so colour barely matters until learnt).
// Returns the number written.
int defaultBlobShapes(const body::BodyModelF &body, std::span<evidence::BlobShape> out);

} // namespace pirouette::core
