// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/silhouette.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/evidence/evidence.h"

using namespace pirouette::evidence;

// Mask quality is measured on simulated recordings (sim_recording_test.cpp).
TEST(Silhouette, RejectsBadConfigAndSize)
{
	BackgroundModel bg;
	SilhouetteConfig cfg;
	cfg.learnFrames = 0;
	EXPECT_FALSE(bg.init(320, 240, cfg).isOk());
	cfg.learnFrames = 1;
	cfg.deepShadowLow = 0.6f; // above shadowLow
	EXPECT_FALSE(bg.init(320, 240, cfg).isOk());
	cfg.deepShadowLow = 0.1f;
	EXPECT_FALSE(bg.init(0, 240, cfg).isOk());
	EXPECT_FALSE(bg.init(4000, 4000, cfg).isOk());
	ASSERT_TRUE(bg.init(32, 24, cfg).isOk());
	std::vector<uint8_t> img(32 * 24 * 3, 10), mask(32 * 24);
	EXPECT_EQ(bg.step({ img.data(), 16, 24, 48 }, mask.data()), -1);
	EXPECT_EQ(bg.step({ nullptr, 32, 24, 96 }, mask.data()), -1);
	EXPECT_EQ(bg.step({ img.data(), 32, 24, 96 }, mask.data()), 0);
	EXPECT_EQ(bg.state(), SilhouetteState::Ready);
	EXPECT_EQ(bg.step({ img.data(), 32, 24, 96 }, mask.data()), 0);
}

namespace {

constexpr int kW = 64, kH = 48;

// A floor-like background: a brown with a texture (plank joints every 6
// columns, 40 % darker, and a tone step every 11 rows), plus a small
// deterministic noise per frame.
uint8_t floorValue(int x, int y, int k, uint32_t frame)
{
	static const float kBrown[3] = { 170.f, 120.f, 80.f };
	float v = kBrown[k] * ((x % 6) == 0 ? 0.6f : 1.f) * (((y / 11) % 2) ? 0.9f : 1.f);
	uint32_t h = uint32_t(x) * 73856093u ^ uint32_t(y) * 19349663u ^ uint32_t(k) * 83492791u ^ frame * 2654435761u;
	h ^= h >> 13;
	h *= 0x5bd1e995u;
	h ^= h >> 15;
	v += float(int(h % 5u) - 2); // noise in [-2, 2]
	return uint8_t(std::clamp(v, 0.f, 255.f));
}

struct Scene {
	std::vector<uint8_t> rgb = std::vector<uint8_t>(size_t(kW) * kH * 3);
	void background(uint32_t frame)
	{
		for (int y = 0; y < kH; y++)
			for (int x = 0; x < kW; x++)
				for (int k = 0; k < 3; k++)
					rgb[size_t(y * kW + x) * 3 + size_t(k)] = floorValue(x, y, k, frame);
	}
	ImageView view() const { return { rgb.data(), kW, kH, kW * 3 }; }
};

BackgroundModel learnt(const SilhouetteConfig &cfg, Scene &s)
{
	BackgroundModel bg;
	EXPECT_TRUE(bg.init(kW, kH, cfg).isOk());
	std::vector<uint8_t> mask(size_t(kW) * kH);
	for (int f = 0; f < cfg.learnFrames; f++) {
		s.background(uint32_t(f));
		bg.step(s.view(), mask.data());
	}
	EXPECT_EQ(bg.state(), SilhouetteState::Ready);
	return bg;
}

// Trapezoid profile over [a, b): 0 at the ends, 1 inside, linear over 8 pixels.
float ramp(int v, int a, int b) { return std::min({ 1.f, float(v - a + 1) / 8.f, float(b - v) / 8.f }); }

// Share of the rectangle's pixels that are foreground.
double share(const std::vector<uint8_t> &mask, int x0, int y0, int x1, int y1)
{
	int n = 0, fg = 0;
	for (int y = y0; y < y1; y++)
		for (int x = x0; x < x1; x++) {
			fg += mask[size_t(y * kW + x)] != 0;
			n++;
		}
	return double(fg) / double(n);
}

} // namespace

// A subject whose colour is the floor's mean colour at half the brightness
// passes the per-pixel test as a shadow; over the textured floor the texture
// test finds it (the floor's joints vanish under it, α = I / E turns rough).
// A soft shadow, the same floor darkened smoothly (α down to 0.4 with
// 8-pixel ramps at its edges), keeps its joints and stays background.
TEST(Silhouette, TextureTellsSubjectFromShadowOnTheFloor)
{
	SilhouetteConfig cfg;
	Scene s;
	BackgroundModel bg = learnt(cfg, s);
	std::vector<uint8_t> mask(size_t(kW) * kH);
	s.background(100);
	// Subject: x in [8, 24), y in [8, 40): uniform (85, 60, 40).
	for (int y = 8; y < 40; y++)
		for (int x = 8; x < 24; x++) {
			uint8_t *p = &s.rgb[size_t(y * kW + x) * 3];
			p[0] = 85;
			p[1] = 60;
			p[2] = 40;
		}
	// Shadow: x in [36, 60), y in [8, 40): floor * α, a soft shadow (α
	// down to 0.4, its edges ramps of 8 pixels).
	for (int y = 8; y < 40; y++)
		for (int x = 36; x < 60; x++) {
			const float a = 1.f - 0.6f * ramp(x, 36, 60) * ramp(y, 8, 40);
			uint8_t *p = &s.rgb[size_t(y * kW + x) * 3];
			for (int k = 0; k < 3; k++)
				p[k] = uint8_t(float(p[k]) * a);
		}
	bg.step(s.view(), mask.data());
	const double subject = share(mask, 8, 8, 24, 40), shadow = share(mask, 36, 8, 60, 40);
	printf("subject foreground %.3f, shadow foreground %.3f\n", subject, shadow);
	EXPECT_GT(subject, 0.8);
	EXPECT_LT(shadow, 0.05);

	// Without the texture test the subject is lost (what it guards against).
	cfg.textureRadius = 0;
	Scene s2;
	BackgroundModel off = learnt(cfg, s2);
	std::vector<uint8_t> mask2(size_t(kW) * kH);
	off.step(s.view(), mask2.data());
	EXPECT_LT(share(mask2, 8, 8, 24, 40), 0.3);
}

// Outside the floor region a darker copy of the background is foreground
// (no shadow can fall there); inside it the same soft darkening over a
// textureless background is a shadow.
TEST(Silhouette, ShadowBandOnlyOnTheFloorRegion)
{
	SilhouetteConfig cfg;
	BackgroundModel bg;
	ASSERT_TRUE(bg.init(kW, kH, cfg).isOk());
	std::vector<uint8_t> region(size_t(kW) * kH), mask(size_t(kW) * kH);
	for (int y = 0; y < kH; y++)
		for (int x = 0; x < kW; x++)
			region[size_t(y * kW + x)] = x >= kW / 2; // right half: floor
	bg.setShadowRegion(region.data());
	std::vector<uint8_t> img(size_t(kW) * kH * 3);
	auto fill = [&](uint32_t frame, float dark) {
		for (int y = 0; y < kH; y++)
			for (int x = 0; x < kW; x++)
				for (int k = 0; k < 3; k++) {
					const float base = k == 0 ? 190.f : k == 1 ? 200.f : 220.f; // pale wall
					// Soft-edged patches (8-pixel ramps) left and right.
					const float in =
						y >= 12 && y < 36
							? ramp(y, 12, 36) * (x >= 8 && x < 24    ? ramp(x, 8, 24)
									     : x >= 40 && x < 56 ? ramp(x, 40, 56)
												 : 0.f)
							: 0.f;
					const uint32_t h = (uint32_t(x * 31 + y * 17 + k * 7) + frame * 13u) % 5u;
					img[size_t(y * kW + x) * 3 + size_t(k)] =
						uint8_t(base * (1.f - (1.f - dark) * in) + float(int(h) - 2));
				}
	};
	for (int f = 0; f < cfg.learnFrames; f++) {
		fill(uint32_t(f), 1.f);
		bg.step({ img.data(), kW, kH, kW * 3 }, mask.data());
	}
	fill(50, 0.5f);
	bg.step({ img.data(), kW, kH, kW * 3 }, mask.data());
	// Inner parts (darker than farShadowLow 0.75 on the wall side).
	const double wall = share(mask, 14, 20, 18, 28), floor = share(mask, 40, 12, 56, 36);
	printf("darker copy: before the wall %.3f, on the floor %.3f foreground\n", wall, floor);
	EXPECT_GT(wall, 0.95);
	EXPECT_LT(floor, 0.05);
	// No region set (nullptr): shadows everywhere, the old behaviour.
	bg.setShadowRegion(nullptr);
	bg.step({ img.data(), kW, kH, kW * 3 }, mask.data());
	EXPECT_LT(share(mask, 14, 20, 18, 28), 0.05);
}

// The floor region of a camera 3 m above the floor looking straight down
// (fx = fy = 100, 64x48): the image centre sees the volume's floor; the
// corner sees the floor at (-960, -720) mm, outside a ±500 mm footprint
// and inside it grown by 1 m; a camera looking up sees no floor at all.
TEST(Silhouette, FloorShadowRegionFromTheCalibration)
{
	pirouette::common::CameraCalibration cam;
	cam.imageWidth = kW;
	cam.imageHeight = kH;
	cam.cameraMatrix << 100, 0, 32, 0, 100, 24, 0, 0, 1;
	cam.R << 1, 0, 0, 0, 0, 1, 0, -1, 0; // camera z = world -y
	cam.T = Eigen::Vector3d(0, 0, 3000);
	pirouette::common::CaptureVolume vol;
	vol.minMm = Eigen::Vector3d(-500, 0, -500);
	vol.maxMm = Eigen::Vector3d(500, 2000, 500);
	std::vector<uint8_t> region(size_t(kW) * kH);
	floorShadowRegion(cam, vol, 0.f, region.data());
	EXPECT_EQ(region[size_t(24 * kW + 32)], 1);
	EXPECT_EQ(region[0], 0);
	floorShadowRegion(cam, vol, 1000.f, region.data());
	EXPECT_EQ(region[0], 1);
	cam.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // camera z = world +y: the ceiling
	cam.T = Eigen::Vector3d(0, 0, -3000); // still 3 m above the floor
	floorShadowRegion(cam, vol, 1000.f, region.data());
	EXPECT_EQ(std::count(region.begin(), region.end(), uint8_t(1)), 0);
}
