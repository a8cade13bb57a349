// SPDX-License-Identifier: Apache-2.0
#pragma once

// Per-camera colour background model and foreground masks (first step of the
// image evidence, paper §6 / ref [4]). Pixels are tested with the brightness
// and chromaticity distortions of Horprasert, Harwood & Davis (1999): a pixel
// whose colour is a scaled copy of the background colour (0.45 < α < 1.3 and a
// small chromatic distortion) is background or a cast shadow / highlight, so
// shadows on the floor and slow global illumination changes do not become
// foreground. The shadow band applies only where a shadow can fall (the floor
// around the capture volume, setShadowRegion), and there a darkened pixel
// stays background only if the floor's texture survives under it (a subject
// of the floor's hue replaces it). The per-pixel mean follows background
// pixels slowly (drift).
//
// Lifecycle: init() allocates everything; then step() per frame set. The first
// `learnFrames` frames of each camera are the learning phase (empty scene):
// step() returns state Learning and no mask until they are in.

#include <cstdint>
#include <span>
#include <vector>

#include "pirouette/common/status.h"

namespace pirouette::evidence {

inline constexpr int kMaxCameras = 8;
inline constexpr int kMaxImagePixels = 1280 * 720;

// An 8-bit RGB image (RGB24, rows of `stride` bytes). data == nullptr means the
// camera delivered nothing for this frame set.
struct ImageView {
	const uint8_t *data = nullptr;
	int width = 0;
	int height = 0;
	int stride = 0;
};

struct SilhouetteConfig {
	int learnFrames = 20;     // empty-scene frames averaged per camera
	float noiseFloor = 2.5f;  // minimum per-channel σ (8-bit levels): sensor noise
	float chromaSigma = 4.0f; // chromatic distortion (in σ) above which a pixel is foreground
	float brightSigma = 5.0f; // brightness change (in σ) needed outside the shadow band
	float shadowLow = 0.45f;  // α ≥ shadowLow with small chroma distortion: shadow, not foreground
	// Contact shadows under the feet get darker (α ≈ 0.1-0.4 in the
	// simulator, where overlapping parts add up); kept as foreground they
	// carved a slab under the feet that pulled the shin and foot blobs
	// ~200 mm down (docs/results.md, `pirouette bench evidence`).
	float highlightHigh = 1.3f;   // α ≤ highlightHigh: highlight / drift, not foreground
	float deepShadowLow = 0.1f;   // α in [deepShadowLow, shadowLow): a deep (contact) shadow if
	float deepChromaSigma = 2.0f; // its chromatic distortion is below this (stricter: dark cloth
				      // in front of the floor has a small but non-zero one)
	float adaptRate = 0.05f;      // blend of the mean towards background pixels, per visit of a
				      // row (each row is visited every 4th frame)
	float maxForeground = 0.6f;   // more foreground than this share of the image: camera failed
	// Where a shadow can fall. A person standing in the capture volume casts
	// shadows on the floor around them; a pixel whose background is not that
	// floor (a wall behind the subject, far floor) can only darken by a small
	// illumination change, so there the band is [farShadowLow, highlightHigh]
	// and a subject whose colour is a darker copy of the background (a grey
	// shaded white sleeve before a pale wall) stays foreground. The floor
	// region: pixels whose ray meets the plane Y = volume min Y within the
	// volume's XZ footprint grown by shadowMarginMm (EvidenceStage::init).
	// Negative margin: shadows allowed on every pixel.
	float shadowMarginMm = 1000.f;
	float farShadowLow = 0.75f;
	// A shadow darkens the background and keeps its texture (I = α E with
	// α smooth); a subject whose colour happens to be a darker copy of the
	// floor replaces the floor's texture, and α = I / E turns rough. Pixels
	// of the floor region that the test above calls shadow (α <
	// textureAlphaMax) are tested again over the (2 textureRadius + 1)²
	// window around them: the mean squared second difference of α
	// (horizontal and vertical; a linear change of α, a soft shadow's edge,
	// gives none), in units of its noise variance 6 / Σ w E², above
	// textureSigma² makes the pixel foreground. Window pixels already
	// foreground are left out. A textureless background cannot tell and
	// keeps the shadow; a hard shadow edge comes out as a thin band of
	// foreground. textureRadius 0: off.
	int textureRadius = 2;
	float textureSigma = 2.0f;
	float textureAlphaMax = 0.95f;
};

enum class SilhouetteState : uint8_t { Learning, Ready };

// One camera's background model. Buffers sized at init.
class BackgroundModel
{
public:
	Status init(int width, int height, const SilhouetteConfig &config);

	// Learning: accumulates the frame. Ready: writes mask (width*height bytes,
	// 1 = foreground, 0 = background/shadow) and adapts the model. Returns the
	// foreground pixel count (0 while learning), or -1 for a size mismatch.
	int step(const ImageView &image, uint8_t *mask);

	// Back to Learning: the next learnFrames frames are learnt afresh
	// (background re-learn). Allocation-free (clears the accumulators).
	void restartLearning();
	// Pixels (width*height, 1 = the background there is floor a shadow can
	// fall on) where the shadow band applies; elsewhere the band starts at
	// farShadowLow. nullptr: shadows allowed everywhere (the init() state).
	void setShadowRegion(const uint8_t *floor);

	SilhouetteState state() const { return state_; }
	int learnedFrames() const { return learned_; }
	int width() const { return width_; }
	int height() const { return height_; }

private:
	void finishLearning();
	void refreshRow(size_t o, int n);

	SilhouetteConfig config_;
	int width_ = 0;
	int height_ = 0;
	int learned_ = 0;
	uint64_t frames_ = 0;
	SilhouetteState state_ = SilhouetteState::Learning;
	// Planar per-pixel model: mean colour and 1/σ² per channel, and derived
	// from them (refreshed where the mean adapts): α = Σ I·alphaK_k, with
	// alphaK_k = w_k E_k / Σ w E², and energy_ = Σ w E², so the per-pixel test
	// needs no division.
	std::vector<float> mean_[3];
	std::vector<float> invVar_[3];
	std::vector<float> alphaK_[3];
	std::vector<float> energy_;
	std::vector<float> lowBound_; // per pixel: lowest α that is still shadow / background
	// Learning accumulators (sum, sum of squares).
	std::vector<float> sum_[3];
	std::vector<float> sumSq_[3];
	int textureTest(uint8_t *mask);

	std::vector<float> rowR_, rowG_, rowB_; // one deinterleaved row
	std::vector<float> alpha_;              // brightness distortion of every pixel this frame
};

} // namespace pirouette::evidence
