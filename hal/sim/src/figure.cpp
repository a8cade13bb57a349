// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/figure.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pirouette::sim {
namespace {

struct V3 {
	float x, y, z;
};
inline V3 load(const float *p) { return { p[0], p[1], p[2] }; }
inline V3 operator+(V3 a, V3 b) { return { a.x + b.x, a.y + b.y, a.z + b.z }; }
inline V3 operator-(V3 a, V3 b) { return { a.x - b.x, a.y - b.y, a.z - b.z }; }
inline V3 operator*(float s, V3 a) { return { s * a.x, s * a.y, s * a.z }; }
inline float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x }; }
inline V3 normalized(V3 a, V3 fallback)
{
	const float n = std::sqrt(dot(a, a));
	return n > 1e-6f ? (1.f / n) * a : fallback;
}

const Joint kParents[kJointCount] = {
	kPelvis, kPelvis, kThorax, kNeck, kThorax, kLShoulder, kLElbow, kLWrist, kThorax, kRShoulder,
	kRElbow, kRWrist, kPelvis, kLHip, kLKnee,  kLAnkle,    kPelvis, kRHip,   kRKnee,  kRAnkle,
};

const char *const kNames[kJointCount] = {
	"pelvis",  "thorax", "neck",  "head_top", "l_shoulder", "l_elbow", "l_wrist", "l_hand", "r_shoulder", "r_elbow",
	"r_wrist", "r_hand", "l_hip", "l_knee",   "l_ankle",    "l_toe",   "r_hip",   "r_knee", "r_ankle",    "r_toe",
};

// Frame from an "up" direction and a rough "side" (towards the body's left).
void frameFrom(V3 up, V3 side, float *rows)
{
	const V3 u = normalized(up, { 0.f, 1.f, 0.f });
	V3 s = side - dot(side, u) * u;
	s = normalized(s, normalized(cross(u, { 0.f, 0.f, 1.f }), { 1.f, 0.f, 0.f }));
	const V3 f = cross(s, u);
	const float r[9] = { s.x, s.y, s.z, u.x, u.y, u.z, f.x, f.y, f.z };
	memcpy(rows, r, sizeof(r));
}

void set(Skeleton &s, Joint j, V3 v)
{
	s.p[j][0] = v.x;
	s.p[j][1] = v.y;
	s.p[j][2] = v.z;
}

// Builds a skeleton in a body-local frame (x = body's left, y up, z forward)
// and places it at (x, z) with the given heading (rotation about Y).
struct LocalPose {
	float pelvisY = 980.f;
	float thighL = 0.f, thighR = 0.f; // forward swing, rad
	float kneeL = 0.f, kneeR = 0.f;   // flexion, rad
	float armL = 0.f, armR = 0.f;     // forward swing, rad
	float armOut = 0.12f;             // abduction, rad
	float elbow = 0.3f;               // flexion, rad
};

Skeleton place(const LocalPose &lp, double x, double z, double heading)
{
	Skeleton s;
	const V3 pelvis = { 0.f, lp.pelvisY, 0.f };
	set(s, kPelvis, pelvis);
	const V3 thorax = pelvis + V3{ 0.f, 430.f, 0.f };
	set(s, kThorax, thorax);
	const V3 neck = pelvis + V3{ 0.f, 560.f, 5.f };
	set(s, kNeck, neck);
	set(s, kHeadTop, neck + V3{ 0.f, 245.f, 15.f });
	for (int side = 0; side < 2; ++side) {
		const float sx = side == 0 ? 1.f : -1.f; // left = +x
		const float arm = side == 0 ? lp.armL : lp.armR;
		const V3 sh = thorax + V3{ sx * 185.f, -10.f, 0.f };
		const V3 dUpper = { sx * std::sin(lp.armOut), -std::cos(lp.armOut) * std::cos(arm),
				    std::cos(lp.armOut) * std::sin(arm) };
		const V3 el = sh + 290.f * dUpper;
		const float fa = arm + lp.elbow;
		const V3 dFore = { sx * std::sin(lp.armOut), -std::cos(lp.armOut) * std::cos(fa),
				   std::cos(lp.armOut) * std::sin(fa) };
		const V3 wr = el + 260.f * dFore;
		const V3 ha = wr + 95.f * dFore;
		set(s, side == 0 ? kLShoulder : kRShoulder, sh);
		set(s, side == 0 ? kLElbow : kRElbow, el);
		set(s, side == 0 ? kLWrist : kRWrist, wr);
		set(s, side == 0 ? kLHand : kRHand, ha);
		const float th = side == 0 ? lp.thighL : lp.thighR;
		const float kn = side == 0 ? lp.kneeL : lp.kneeR;
		const V3 hip = pelvis + V3{ sx * 95.f, -65.f, 0.f };
		const V3 knee = hip + 430.f * V3{ 0.f, -std::cos(th), std::sin(th) };
		const V3 ankle = knee + 420.f * V3{ 0.f, -std::cos(th - kn), std::sin(th - kn) };
		const V3 toe = ankle + V3{ 0.f, -45.f, 150.f };
		set(s, side == 0 ? kLHip : kRHip, hip);
		set(s, side == 0 ? kLKnee : kRKnee, knee);
		set(s, side == 0 ? kLAnkle : kRAnkle, ankle);
		set(s, side == 0 ? kLToe : kRToe, toe);
	}
	const float c = static_cast<float>(std::cos(heading)), sn = static_cast<float>(std::sin(heading));
	for (auto &p : s.p) {
		const float lx = p[0], lz = p[2];
		p[0] = c * lx + sn * lz + static_cast<float>(x);
		p[2] = -sn * lx + c * lz + static_cast<float>(z);
	}
	return s;
}

} // namespace

const char *jointName(Joint j) { return j < kJointCount ? kNames[j] : "?"; }
Joint jointParent(Joint j) { return j < kJointCount ? kParents[j] : kPelvis; }

bool BodyShape::preset(const char *name, BodyShape &out)
{
	BodyShape s;
	if (!strcmp(name, "default")) {
	} else if (!strcmp(name, "slim")) {
		s.girth = 0.8f;
		s.torsoWidth = 0.9f;
	} else if (!strcmp(name, "heavy")) {
		s.girth = 1.25f;
		s.torsoWidth = 1.2f;
	} else if (!strcmp(name, "tall")) {
		s.limbLength = 1.1f;
	} else if (!strcmp(name, "short")) {
		s.limbLength = 0.9f;
	} else {
		return false;
	}
	out = s;
	return true;
}

BodyShape BodyShape::withAppearance(uint64_t seed) const
{
	BodyShape s = *this;
	uint64_t z = seed * 0xD1342543DE82EF95ull + 0x2545F4914F6CDD1Dull;
	auto u = [&z]() { // splitmix64 -> [0, 1)
		z += 0x9E3779B97F4A7C15ull;
		uint64_t x = z;
		x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
		x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
		x ^= x >> 31;
		return static_cast<float>(x >> 40) * (1.f / 16777216.f);
	};
	auto pick = [&](const uint8_t(*table)[3], int n, uint8_t *out) {
		const int i = std::min(n - 1, static_cast<int>(u() * static_cast<float>(n)));
		memcpy(out, table[i], 3);
	};
	static const uint8_t kSkin[][3] = { { 250, 214, 190 }, { 224, 172, 140 }, { 190, 140, 100 },
					    { 150, 100, 70 },  { 110, 72, 50 },   { 80, 55, 40 } };
	static const uint8_t kHair[][3] = { { 20, 15, 10 },    { 60, 40, 25 },  { 120, 80, 40 },
					    { 200, 170, 110 }, { 150, 60, 30 }, { 180, 180, 175 } };
	static const uint8_t kCloth[][3] = { { 40, 90, 170 },   { 200, 40, 40 },  { 240, 240, 235 }, { 30, 30, 30 },
					     { 60, 150, 70 },   { 240, 200, 40 }, { 130, 60, 150 },  { 250, 130, 40 },
					     { 120, 120, 125 }, { 90, 200, 220 }, { 230, 120, 170 }, { 100, 70, 40 } };
	static const uint8_t kTrousers[][3] = { { 45, 45, 55 }, { 30, 50, 110 }, { 140, 120, 90 },
						{ 20, 20, 20 }, { 90, 90, 95 },  { 60, 80, 50 } };
	static const uint8_t kShoes[][3] = { { 235, 235, 230 }, { 20, 20, 20 }, { 150, 40, 40 }, { 90, 60, 40 } };
	pick(kSkin, 6, s.skin);
	pick(kHair, 6, s.hair);
	pick(kCloth, 12, s.shirt);
	pick(kTrousers, 6, s.trousers);
	pick(kShoes, 4, s.shoes);
	memcpy(s.sleeveL, s.shirt, 3);
	memcpy(s.sleeveR, s.shirt, 3);
	s.ownSleeveColours = u() < 0.5f;
	if (s.ownSleeveColours) {
		pick(kCloth, 12, s.sleeveL);
		pick(kCloth, 12, s.sleeveR);
	}
	const float sl = u();
	s.sleeves = sl < 0.25f ? 0 : sl < 0.65f ? 1 : 2;
	s.shorts = u() < 0.3f;
	s.hairLength = 0.8f + 0.7f * u();
	return s;
}

int buildBody(Skeleton &sk, const BodyShape &shape, Scene &scene)
{
	if (shape.limbLength != 1.f) {
		Skeleton orig = sk;
		// Enum order is topological (parents first).
		for (int j = 1; j < kJointCount; ++j) {
			const Joint pj = kParents[j];
			for (int k = 0; k < 3; ++k)
				sk.p[j][k] = sk.p[pj][k] + shape.limbLength * (orig.p[j][k] - orig.p[pj][k]);
		}
	}
	if (scene.count + kPartCount + 1 > Scene::kMaxPrimitives)
		return 0;
	const int before = scene.count;
	const float g = shape.girth, tw = shape.torsoWidth;
	auto J = [&](Joint j) {
		return load(sk.p[j]);
	};
	auto cap = [&](V3 a, V3 b, float r, const uint8_t *rgb, BodyPart part) {
		const float pa[3] = { a.x, a.y, a.z }, pb[3] = { b.x, b.y, b.z };
		scene.add(Primitive::capsule(pa, pb, r * g, rgb, part));
	};
	auto ell = [&](V3 c, const float *axes, float rx, float ry, float rz, const uint8_t *rgb, BodyPart part) {
		const float pc[3] = { c.x, c.y, c.z }, radii[3] = { rx * g, ry, rz * g };
		scene.add(Primitive::ellipsoid(pc, axes, radii, rgb, part));
	};
	const V3 left = J(kLShoulder) - J(kRShoulder);
	// Head (+ hair) and neck.
	float axes[9];
	const V3 neck = J(kNeck), top = J(kHeadTop);
	frameFrom(top - neck, left, axes);
	const float headLen = std::sqrt(dot(top - neck, top - neck));
	const V3 headC = neck + 0.5f * (top - neck);
	ell(headC, axes, 88.f, 0.5f * headLen, 100.f, shape.skin, kPartHead);
	const V3 upH = { axes[3], axes[4], axes[5] }, fwdH = { axes[6], axes[7], axes[8] };
	const float hl = shape.hairLength;
	ell(headC + (0.12f * headLen - 0.1f * headLen * (hl - 1.f)) * upH - (14.f + 10.f * (hl - 1.f)) * fwdH, axes,
	    92.f, 0.42f * headLen * hl, 100.f, shape.hair, kPartHead);
	cap(J(kThorax) + 0.5f * (neck - J(kThorax)), headC - (0.2f * headLen) * upH, 46.f, shape.skin, kPartNeck);
	// Torso and hips.
	const V3 pelvis = J(kPelvis), thorax = J(kThorax);
	frameFrom(thorax - pelvis, left, axes);
	const float torsoLen = std::sqrt(dot(thorax - pelvis, thorax - pelvis));
	ell(pelvis + 0.55f * (thorax - pelvis), axes, 160.f * tw, 0.62f * torsoLen, 105.f, shape.shirt, kPartTorso);
	cap(J(kLShoulder), J(kRShoulder), 55.f, shape.shirt, kPartShoulders);
	cap(J(kLHip), J(kRHip), 92.f * tw, shape.trousers, kPartHips);
	// Arms: sleeves (to the elbow by default), forearms and hands.
	const uint8_t *sl = shape.ownSleeveColours ? shape.sleeveL : shape.shirt;
	const uint8_t *sr = shape.ownSleeveColours ? shape.sleeveR : shape.shirt;
	cap(J(kLShoulder), J(kLElbow), 44.f, shape.sleeves >= 1 ? sl : shape.skin, kPartUpperArmL);
	cap(J(kRShoulder), J(kRElbow), 44.f, shape.sleeves >= 1 ? sr : shape.skin, kPartUpperArmR);
	cap(J(kLElbow), J(kLWrist), 35.f, shape.sleeves >= 2 ? sl : shape.skin, kPartForearmL);
	cap(J(kRElbow), J(kRWrist), 35.f, shape.sleeves >= 2 ? sr : shape.skin, kPartForearmR);
	cap(J(kLWrist), J(kLHand), 30.f, shape.skin, kPartHandL);
	cap(J(kRWrist), J(kRHand), 30.f, shape.skin, kPartHandR);
	// Legs: trousers, shoes.
	cap(J(kLHip), J(kLKnee), 72.f, shape.trousers, kPartThighL);
	cap(J(kRHip), J(kRKnee), 72.f, shape.trousers, kPartThighR);
	cap(J(kLKnee), J(kLAnkle), 52.f, shape.shorts ? shape.skin : shape.trousers, kPartShinL);
	cap(J(kRKnee), J(kRAnkle), 52.f, shape.shorts ? shape.skin : shape.trousers, kPartShinR);
	const float shoeR = 42.f * g;
	auto shoe = [&](Joint knee, Joint ankle, Joint toe, BodyPart part) {
		const V3 a = J(ankle), t = J(toe);
		const V3 down = normalized(a - J(knee), { 0.f, -1.f, 0.f });
		const V3 d = t - a;
		const V3 fwd = normalized(d - dot(d, down) * down, { 0.f, 0.f, 1.f });
		// Heel: 45 mm behind the ankle, as far down the shin line as the toe.
		V3 heel = a + dot(d, down) * down - 45.f * fwd, tip = t;
		heel.y = std::max(heel.y, shoeR);
		tip.y = std::max(tip.y, shoeR);
		cap(heel, tip, 42.f, shape.shoes, part);
	};
	shoe(kLKnee, kLAnkle, kLToe, kPartFootL);
	shoe(kRKnee, kRAnkle, kRToe, kPartFootR);
	return scene.count - before;
}

Skeleton syntheticWalker(double tSec, double radiusMm)
{
	const double speed = 600.0; // mm/s along the circle
	const double alpha = tSec * speed / radiusMm;
	const double phase = 2.0 * M_PI * 0.9 * tSec;
	LocalPose lp;
	lp.pelvisY = static_cast<float>(975.0 + 15.0 * std::cos(2.0 * phase));
	lp.thighL = static_cast<float>(0.42 * std::sin(phase));
	lp.thighR = -lp.thighL;
	lp.kneeL = static_cast<float>(0.55 * std::max(0.0, std::sin(phase + M_PI / 2)));
	lp.kneeR = static_cast<float>(0.55 * std::max(0.0, std::sin(phase - M_PI / 2)));
	lp.armL = static_cast<float>(-0.35 * std::sin(phase));
	lp.armR = -lp.armL;
	// Position on the circle; forward = the tangent (-sin a, cos a) in (x, z).
	const double x = radiusMm * std::cos(alpha), z = radiusMm * std::sin(alpha);
	// heading h rotates local +z to (sin h, cos h): tangent => h = atan2(-sin a, cos a).
	const double heading = std::atan2(-std::sin(alpha), std::cos(alpha));
	return place(lp, x, z, heading);
}

Skeleton standingPose(double xMm, double zMm, double headingRad)
{
	LocalPose lp;
	lp.armOut = 0.6f;
	lp.elbow = 0.1f;
	lp.thighL = 0.15f;
	lp.thighR = -0.1f;
	lp.kneeL = 0.1f;
	return place(lp, xMm, zMm, headingRad);
}

} // namespace pirouette::sim
