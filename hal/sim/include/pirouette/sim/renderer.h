// SPDX-License-Identifier: Apache-2.0
#pragma once

// Per-camera software renderer: ray-casts the scene primitives against
// per-pixel rays precomputed through the lens model (so distortion is exact),
// over a static textured room (floor Y = 0 and walls) with per-pixel depth,
// Lambert shading, soft floor shadows from a top-down shadow map, a global
// gain (illumination drift, exposure jumps) and Gaussian sensor noise.
// Everything is allocated in init(); render() does not allocate.

#include <cstdint>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/sim/scene.h"

namespace pirouette::sim {

struct RenderParams {
	uint64_t backgroundSeed = 1;   // texture of the room (same for all frames)
	float roomHalfSizeMm = 4500.f; // walls at |X|, |Z| = this
	float roomHeightMm = 3200.f;
	bool shadows = true;
	float shadowStrength = 0.45f; // darkening right under a body part
	float ambient = 0.45f;        // shading of primitives: ambient + (1-ambient) * lambert
};

// Top-down soft-shadow map of a scene on the floor (light mostly from above):
// the same for every camera, so the world builds it once per trigger slot.
struct ShadowMap {
	static constexpr int kCells = 64;
	static constexpr float kExtentMm = 2400.f; // covers |x|, |z| < this
	std::vector<float> darkening;              // kCells^2, 0..0.85
	int i0 = 0, i1 = -1, j0 = 0, j1 = -1;      // bounding box of the non-zero cells
	void build(const Scene &scene, float strength);
	bool empty() const { return i1 < i0; }
};

class CameraRenderer
{
public:
	// Allocates the ray table, background, depth and shadow buffers.
	bool init(const common::CameraCalibration &cam, const RenderParams &params);

	int width() const { return width_; }
	int height() const { return height_; }

	// Renders `scene` into `rgb` (width*height*3, RGB order, row stride
	// width*3). `mask` (optional, width*height) gets 255 where a subject
	// primitive is the visible surface, else 0. `gain` scales all radiance
	// (illumination drift, exposure), `noiseSigma` is the std-dev of additive
	// Gaussian noise in grey levels, `noiseSeed` picks the noise pattern
	// (deterministic per frame and camera).
	// `shadow` (optional) is the scene's shadow map built by the caller; when
	// null and shadows are on, the renderer builds its own.
	void render(const Scene &scene, uint8_t *rgb, uint8_t *mask, float gain, float noiseSigma, uint64_t noiseSeed,
		    const ShadowMap *shadow = nullptr);

	// The static background (no subject, gain 1, no noise), RGB.
	const uint8_t *background() const { return background_.data(); }

private:
	struct Prepared;
	void drawPrimitive(const Primitive &p, uint8_t *rgb, uint8_t *mask);
	void shadeFloor(const ShadowMap &map, uint8_t *rgb);

	int width_ = 0, height_ = 0;
	RenderParams params_;
	common::Projector proj_;
	std::vector<float> rays_; // unit ray per pixel, camera frame (x, y, z)
	std::vector<uint8_t> background_;
	std::vector<float> bgDepth_; // camera-frame z of the background surface
	std::vector<float> zbuf_;
	std::vector<int32_t> floorPix_; // pixels whose background is the floor
	std::vector<float> floorXZ_;    // their floor point (x, z) in shadow-map cells
	ShadowMap ownShadow_;
	std::vector<float> noise_;         // N(0,1) table
	std::vector<int16_t> noiseScaled_; // noise_ * scaledSigma_, rounded
	float scaledSigma_ = 0.f;
	float lightCam_[3] = {}; // direction towards the light, camera frame
	float rw_[9] = {};       // camera -> world rotation (R^T), row-major
};

} // namespace pirouette::sim
