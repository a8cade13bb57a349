// SPDX-License-Identifier: Apache-2.0
#pragma once

// The simulated subject (host only: links the mocap readers). hal_sim renders
// posed primitives and knows nothing of tracking; this turns a clip into
// poses with the body model's FK, the poses into joints and the joints into
// primitives (sim::buildBody). Used by `pirouette sim render` (recordings)
// and by the sim board's live mode (`pirouette firmware`, no recording).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pirouette/body/body.h"
#include "pirouette/sim/figure.h"
#include "pirouette/sim/world.h"

namespace pirouette::firmware {

// The body model's bone frames -> the renderer's joints.
sim::Skeleton skeletonFromFk(const body::BodyModel &m, const body::FkResult<double> &fk);

struct MotionOptions {
	double rateHz = 30.0;    // the rig's frame rate (the clip is resampled to it)
	uint64_t background = 0; // empty-scene slots before the subject appears
	uint64_t frames = 0;     // motion frames to keep (0 = the whole clip; synthetic: 10 s)
	double bvhUnitMm = 0;    // mm per BVH unit (0 = guessed)
	bool center = true;      // centre the clip's mean XZ at 0
	bool ground = true;      // lowest ankle of the clip at kGroundAnkleMm above Y = 0
	// The segment: motion frames [start, start + frames) at the rig rate.
	// centre and ground use the whole clip, so a segment keeps the height and
	// place it has in the take.
	uint64_t start = 0;
	// Placement of the segment in the capture volume (mocap clips only): the
	// segment is turned by placeYawRad about the vertical through its mean
	// root XZ, and that mean is moved to (placeXMm, placeZMm).
	bool place = false;
	double placeXMm = 0, placeZMm = 0, placeYawRad = 0;
	sim::BodyShape shape;
};

// Ground rule: the lowest ankle joint of a clip is put this high above the
// floor (CMU's standing ankles are 80-110 mm above its floor; the lowest
// over a jumping-jack take is 83 mm). The shoes are flattened onto the
// floor by sim::buildBody where the rigid foot would go through it.
constexpr double kGroundAnkleMm = 80.0;

// Placement from a seed: mean root XZ uniform in a disc of radiusMm around
// the origin, heading uniform in [-pi, pi). Deterministic in the seed.
void placementFromSeed(uint64_t seed, double radiusMm, MotionOptions &opts);

// Subject motion: retargeted mocap through the body model, or the synthetic
// walker. Gives the scene per slot and the 15 evaluation joints; after the
// last frame the subject holds its last pose.
struct SimMotion : sim::SceneSource {
	bool synthetic = false;
	uint64_t start = 0; // synthetic: time offset in frames
	body::BodyModel model;
	std::vector<body::Pose<double>> poses;
	uint64_t frames = 0;
	uint64_t background = 0;
	double rate = 30.0;
	sim::BodyShape shape;
	std::string clipName;

	size_t index(uint64_t slot) const;
	sim::Skeleton skeleton(uint64_t slot, std::array<Eigen::Vector3d, body::kNumEvalJoints> *joints) const;
	void sceneAt(uint64_t slot, int64_t slotNs, bool background, sim::Scene &scene) override;
};

// CLIP: {"synthetic"}, {a.bvh}, or {a.asf, a.amc} (either order). Throws
// std::runtime_error (or mocap::ParseError) naming the file and what was
// expected. `note` (optional) gets what was changed that a user should
// know (e.g. the clip moved in Y to stand on the floor), else stays empty.
void loadMotion(const std::vector<std::string> &clip, const MotionOptions &opts, SimMotion &out,
		std::string *note = nullptr);

} // namespace pirouette::firmware
