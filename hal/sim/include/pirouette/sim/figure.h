// SPDX-License-Identifier: Apache-2.0
#pragma once

// The subject as clothed body parts. The caller supplies joint positions
// (world mm) — from the body model's FK in the CLI, or from the synthetic
// walker below in tests and benchmarks — and a BodyShape; buildBody() turns
// them into capsules and ellipsoids coloured like clothing (skin, shirt,
// trousers, shoes). Bone lengths therefore come from whatever produced the
// joints; BodyShape can scale lengths and girth to make a subject that
// differs from the tracker's default body (model mismatch).

#include <cstdint>

#include "pirouette/sim/scene.h"

namespace pirouette::sim {

enum Joint : uint8_t {
	kPelvis,
	kThorax, // upper chest, between the shoulders
	kNeck,   // base of the head
	kHeadTop,
	kLShoulder,
	kLElbow,
	kLWrist,
	kLHand, // fingertips direction end
	kRShoulder,
	kRElbow,
	kRWrist,
	kRHand,
	kLHip,
	kLKnee,
	kLAnkle,
	kLToe,
	kRHip,
	kRKnee,
	kRAnkle,
	kRToe,
	kJointCount
};

const char *jointName(Joint j);

struct Skeleton {
	float p[kJointCount][3] = {}; // world mm, Y up
};

// Parent of each joint in the chain used for length scaling (kPelvis: none).
Joint jointParent(Joint j);

enum BodyPart : uint8_t {
	kPartHead,
	kPartNeck,
	kPartTorso,
	kPartHips,
	kPartShoulders,
	kPartUpperArmL,
	kPartUpperArmR,
	kPartForearmL,
	kPartForearmR,
	kPartHandL,
	kPartHandR,
	kPartThighL,
	kPartThighR,
	kPartShinL,
	kPartShinR,
	kPartFootL,
	kPartFootR,
	kPartCount
};

struct BodyShape {
	float girth = 1.f;      // scales all radii
	float limbLength = 1.f; // scales every bone about its parent joint (pelvis stays put)
	float torsoWidth = 1.f; // scales torso/hip width radii only
	uint8_t skin[3] = { 224, 172, 140 };
	uint8_t shirt[3] = { 40, 90, 170 };
	uint8_t trousers[3] = { 45, 45, 55 };
	uint8_t shoes[3] = { 235, 235, 230 };
	uint8_t hair[3] = { 60, 40, 25 };
	// Appearance variety (appearance()): the sleeves' colours per side (the
	// shirt's when unset), how far the sleeves reach (0 none: bare upper
	// arms, 1 to the elbow, 2 to the wrist), shorts (bare shins), the hair's
	// length (scales the hair ellipsoid down the back of the head).
	bool ownSleeveColours = false;
	uint8_t sleeveL[3] = { 40, 90, 170 };
	uint8_t sleeveR[3] = { 40, 90, 170 };
	uint8_t sleeves = 1;
	bool shorts = false;
	float hairLength = 1.f;

	// Presets: "default", "slim", "heavy", "tall", "short".
	static bool preset(const char *name, BodyShape &out);
	// A random appearance from a seed, on this shape's lengths and girth:
	// skin tone, hair colour and length, shirt, trousers or shorts, shoes,
	// sleeve length and (one time in two) left/right sleeves of different
	// colours. Deterministic in the seed.
	BodyShape withAppearance(uint64_t seed) const;
};

// Applies shape.limbLength to the skeleton (in place), then appends the body's
// primitives to `scene`. Returns the number added (0 if the scene is full).
// Shoes: a capsule from the heel (behind the ankle, as low as the toe end)
// to the toe; an end that would go through the floor (Y = 0) is lifted onto
// it, as a shoe flexes on contact, since the rigid foot has no ankle joint.
int buildBody(Skeleton &skeleton, const BodyShape &shape, Scene &scene);

// A deterministic synthetic subject for tests and benchmarks: walks a circle
// of `radiusMm` around the origin with swinging arms and legs; tSec = time.
Skeleton syntheticWalker(double tSec, double radiusMm = 700.0);

// A static T-ish pose standing at (x, z) facing +Z, for mask tests.
Skeleton standingPose(double xMm = 0.0, double zMm = 0.0, double headingRad = 0.0);

} // namespace pirouette::sim
