// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/silhouette.h"

#include <algorithm>
#include <cmath>

#include "pirouette/common/log.h"

namespace pirouette::evidence {

namespace {

struct Thresholds {
	float chroma2, bright2, deepChroma2, deepLo, lo, hi;
};

struct RowModel {
	const float *__restrict kr, *__restrict kg, *__restrict kb; // α coefficients
	const float *__restrict wr, *__restrict wg, *__restrict wb; // 1/σ²
	const float *__restrict en;                                 // Σ w E²
	const float *__restrict lb;                                 // lowest α of the band
};

// The per-pixel test of one row (a function of its own, so GCC vectorises it:
// inside step() it did not). Writes the mask and α, returns the foreground count.
int classifyRow(const float *__restrict pr, const float *__restrict pg, const float *__restrict pb, const RowModel &rm,
		int W, const Thresholds &t, uint8_t *__restrict m, float *__restrict pa)
{
	const float *__restrict kr = rm.kr, *__restrict kg = rm.kg, *__restrict kb = rm.kb;
	const float *__restrict wr = rm.wr, *__restrict wg = rm.wg, *__restrict wb = rm.wb;
	const float *__restrict en = rm.en;
	const float *__restrict lb = rm.lb;
	const float chroma2 = t.chroma2, bright2 = t.bright2, deepChroma2 = t.deepChroma2;
	const float lo = t.lo, hi = t.hi;
	int count = 0;
	for (int x = 0; x < W; x++) {
		const float r = pr[x], g = pg[x], b = pb[x];
		// Brightness distortion α: the scale of the background colour
		// closest to the pixel in σ-weighted RGB (Horprasert et al.);
		// chromatic distortion: the σ-weighted distance left over,
		// Σ w (I - αE)² = Σ w I² - α² Σ w E².
		const float a = r * kr[x] + g * kg[x] + b * kb[x];
		const float q = r * r * wr[x] + g * g * wg[x] + b * b * wb[x];
		const float cd2 = q - a * a * en[x];
		const float bd2 = (a - 1.f) * (a - 1.f) * en[x];
		// lb = deepLo where a shadow can fall, farShadowLow elsewhere (the
		// deep-shadow test only applies where lb < lo).
		const int outsideBand = int(a < lb[x]) | int(a > hi);
		const int deep = int(a < lo) & int(lb[x] < lo) & int(cd2 > deepChroma2);
		const int fg = int(cd2 > chroma2) | deep | (outsideBand & int(bd2 > bright2));
		m[x] = uint8_t(fg);
		pa[x] = a;
		count += fg;
	}
	return count;
}

void deinterleave(const uint8_t *__restrict row, int n, float *__restrict pr, float *__restrict pg,
		  float *__restrict pb)
{
	for (int x = 0; x < n; x++) {
		pr[x] = row[3 * x];
		pg[x] = row[3 * x + 1];
		pb[x] = row[3 * x + 2];
	}
}

// α coefficients w E / Σ w E² and Σ w E² of n pixels.
void refreshCoefficients(const float *__restrict er, const float *__restrict eg, const float *__restrict eb,
			 const float *__restrict wr, const float *__restrict wg, const float *__restrict wb, int n,
			 float *__restrict kr, float *__restrict kg, float *__restrict kb, float *__restrict en)
{
	for (int x = 0; x < n; x++) {
		const float ar = er[x] * wr[x], ag = eg[x] * wg[x], ab = eb[x] * wb[x];
		const float den = er[x] * ar + eg[x] * ag + eb[x] * ab + 1e-3f;
		const float inv = 1.f / den;
		kr[x] = ar * inv;
		kg[x] = ag * inv;
		kb[x] = ab * inv;
		en[x] = den;
	}
}

// Follow slow drift with pixels that look like plain background (α close to
// 1: not shadows).
void adaptRow(const float *__restrict pr, const float *__restrict pg, const float *__restrict pb,
	      const float *__restrict pa, const uint8_t *__restrict m, int n, float rate, float *__restrict er,
	      float *__restrict eg, float *__restrict eb)
{
	for (int x = 0; x < n; x++) {
		const float a = pa[x];
		const float k = float(int(m[x] == 0) & int(a > 0.85f) & int(a < 1.15f)) * rate;
		er[x] += k * (pr[x] - er[x]);
		eg[x] += k * (pg[x] - eg[x]);
		eb[x] += k * (pb[x] - eb[x]);
	}
}

} // namespace

Status BackgroundModel::init(int width, int height, const SilhouetteConfig &config)
{
	if (width <= 0 || height <= 0 || width * height > kMaxImagePixels)
		return Status::error(-E2BIG, "silhouette: image size outside (0, kMaxImagePixels]");
	if (config.learnFrames < 1)
		return Status::error(-EINVAL, "silhouette: learnFrames must be >= 1");
	if (!(config.noiseFloor > 0.f) || !(config.shadowLow > 0.f) || !(config.shadowLow < 1.f) ||
	    !(config.highlightHigh > 1.f) || !(config.deepShadowLow > 0.f) ||
	    !(config.deepShadowLow <= config.shadowLow) || !(config.deepChromaSigma > 0.f) ||
	    !(config.farShadowLow >= config.deepShadowLow) || !(config.farShadowLow < config.highlightHigh))
		return Status::error(-EINVAL, "silhouette: bad noise floor or shadow band");
	config_ = config;
	width_ = width;
	height_ = height;
	learned_ = 0;
	state_ = SilhouetteState::Learning;
	const size_t n = size_t(width) * size_t(height);
	rowR_.assign(size_t(width), 0.f);
	rowG_.assign(size_t(width), 0.f);
	rowB_.assign(size_t(width), 0.f);
	alpha_.assign(n, 0.f);
	energy_.assign(n, 0.f);
	lowBound_.assign(n, config.deepShadowLow);
	for (int k = 0; k < 3; k++) {
		mean_[k].assign(n, 0.f);
		invVar_[k].assign(n, 0.f);
		alphaK_[k].assign(n, 0.f);
		sum_[k].assign(n, 0.f);
		sumSq_[k].assign(n, 0.f);
	}
	return Status::ok();
}

void BackgroundModel::restartLearning()
{
	for (int k = 0; k < 3; k++) {
		std::fill(sum_[k].begin(), sum_[k].end(), 0.f);
		std::fill(sumSq_[k].begin(), sumSq_[k].end(), 0.f);
	}
	learned_ = 0;
	state_ = SilhouetteState::Learning;
}

void BackgroundModel::setShadowRegion(const uint8_t *floor)
{
	for (size_t i = 0; i < lowBound_.size(); i++)
		lowBound_[i] = (floor == nullptr || floor[i] != 0) ? config_.deepShadowLow : config_.farShadowLow;
}

void BackgroundModel::finishLearning()
{
	const float inv = 1.f / float(learned_);
	const float floor2 = config_.noiseFloor * config_.noiseFloor;
	const size_t n = mean_[0].size();
	for (int k = 0; k < 3; k++) {
		// Few learning frames give noisy per-pixel variances; pixels whose
		// estimate came out low would fire on plain sensor noise. The
		// camera-wide mean variance (sensor noise is much the same
		// everywhere) is a second floor.
		double meanVar = 0;
		for (size_t i = 0; i < n; i++) {
			const float m = sum_[k][i] * inv;
			meanVar += std::max(sumSq_[k][i] * inv - m * m, 0.f);
		}
		meanVar /= double(n);
		// Unbiased: the sample variance of N frames is (N-1)/N of the true one.
		if (learned_ > 1)
			meanVar *= double(learned_) / double(learned_ - 1);
		const float floorK = std::max(floor2, float(meanVar));
		for (size_t i = 0; i < n; i++) {
			const float m = sum_[k][i] * inv;
			const float var = std::max(sumSq_[k][i] * inv - m * m, floorK);
			mean_[k][i] = m;
			invVar_[k][i] = 1.f / var;
		}
	}
	refreshRow(0, int(n));
	state_ = SilhouetteState::Ready;
	PLOG(Tracker, Info, "silhouette: background learnt from %d frames (%dx%d)", learned_, width_, height_);
}

void BackgroundModel::refreshRow(size_t o, int n)
{
	refreshCoefficients(mean_[0].data() + o, mean_[1].data() + o, mean_[2].data() + o, invVar_[0].data() + o,
			    invVar_[1].data() + o, invVar_[2].data() + o, n, alphaK_[0].data() + o,
			    alphaK_[1].data() + o, alphaK_[2].data() + o, energy_.data() + o);
}

int BackgroundModel::step(const ImageView &image, uint8_t *mask)
{
	if (image.data == nullptr || image.width != width_ || image.height != height_)
		return -1;

	if (state_ == SilhouetteState::Learning) {
		for (int y = 0; y < height_; y++) {
			const uint8_t *row = image.data + size_t(y) * size_t(image.stride);
			const size_t o = size_t(y) * size_t(width_);
			for (int x = 0; x < width_; x++) {
				for (int k = 0; k < 3; k++) {
					const float v = row[3 * x + k];
					sum_[k][o + x] += v;
					sumSq_[k][o + x] += v * v;
				}
			}
		}
		if (++learned_ >= config_.learnFrames)
			finishLearning();
		return 0;
	}

	const Thresholds t{ config_.chromaSigma * config_.chromaSigma,
			    config_.brightSigma * config_.brightSigma,
			    config_.deepChromaSigma * config_.deepChromaSigma,
			    config_.deepShadowLow,
			    config_.shadowLow,
			    config_.highlightHigh };
	const float rate = config_.adaptRate;
	const int W = width_, H = height_;
	const size_t stride = size_t(image.stride);
	// The mean follows drift on one row in kAdaptRows per frame (a moving
	// stripe): the effective rate is adaptRate / kAdaptRows per frame, and
	// the other rows run a loop without the read-modify-write of the mean.
	constexpr int kAdaptRows = 4;
	const int phase = int(frames_++ % kAdaptRows);
	int count = 0;
	for (int y = 0; y < H; y++) {
		const uint8_t *__restrict row = image.data + size_t(y) * stride;
		const size_t o = size_t(y) * size_t(W);
		float *__restrict er = mean_[0].data() + o;
		float *__restrict eg = mean_[1].data() + o;
		float *__restrict eb = mean_[2].data() + o;
		const float *__restrict wr = invVar_[0].data() + o;
		const float *__restrict wg = invVar_[1].data() + o;
		const float *__restrict wb = invVar_[2].data() + o;
		const float *__restrict kr = alphaK_[0].data() + o;
		const float *__restrict kg = alphaK_[1].data() + o;
		const float *__restrict kb = alphaK_[2].data() + o;
		const float *__restrict en = energy_.data() + o;
		const float *__restrict lb = lowBound_.data() + o;
		uint8_t *__restrict m = mask + o;
		const bool adapt = (y % kAdaptRows) == phase;
		// Deinterleave to float rows first: the arithmetic below then
		// vectorises (SSE2 / NEON) over plain float arrays.
		float *__restrict pr = rowR_.data();
		float *__restrict pg = rowG_.data();
		float *__restrict pb = rowB_.data();
		float *__restrict pa = alpha_.data() + o;
		deinterleave(row, W, pr, pg, pb);
		const int rowCount = classifyRow(pr, pg, pb, { kr, kg, kb, wr, wg, wb, en, lb }, W, t, m, pa);
		if (adapt) {
			adaptRow(pr, pg, pb, pa, m, W, rate, er, eg, eb);
			refreshRow(o, W);
		}
		count += rowCount;
	}
	if (config_.textureRadius > 0)
		count += textureTest(mask);
	return count;
}

// Second look at the floor pixels called shadow: does the background's
// texture survive (I = α₀ E over the window, a shadow) or not (a subject
// of the floor's hue)? Only the few darkened floor pixels are visited.
int BackgroundModel::textureTest(uint8_t *mask)
{
	const int W = width_, H = height_, r = config_.textureRadius;
	const float lo = config_.shadowLow, amax = config_.textureAlphaMax;
	const float tau2 = config_.textureSigma * config_.textureSigma;
	const float *__restrict al = alpha_.data();
	const float *__restrict en = energy_.data();
	int added = 0;
	for (int y = r + 1; y < H - r - 1; y++) {
		const size_t o = size_t(y) * size_t(W);
		for (int x = r + 1; x < W - r - 1; x++) {
			const size_t i = o + size_t(x);
			// Candidates: background by the pixel test, darkened, where
			// shadows can fall (lowBound_ below the shadow band's start).
			if (mask[i] != 0 || !(al[i] < amax) || !(lowBound_[i] < lo))
				continue;
			// Roughness of α over the window: second differences (a
			// linear change of α, a soft shadow's edge, gives none), each
			// in units of its noise variance 6 σ_α² (σ_α² = 1 / Σ w E²).
			// Pixels already foreground (the subject beside its shadow)
			// are left out.
			float sum = 0.f;
			int m = 0;
			for (int dy = -r; dy <= r; dy++) {
				for (int dx = -r; dx <= r; dx++) {
					const size_t j = size_t(y + dy) * size_t(W) + size_t(x + dx);
					if (mask[j] == 1)
						continue;
					if (mask[j - 1] != 1 && mask[j + 1] != 1) {
						const float d = al[j - 1] + al[j + 1] - 2.f * al[j];
						sum += d * d * en[j];
						m++;
					}
					if (mask[j - size_t(W)] != 1 && mask[j + size_t(W)] != 1) {
						const float d = al[j - size_t(W)] + al[j + size_t(W)] - 2.f * al[j];
						sum += d * d * en[j];
						m++;
					}
				}
			}
			if (m >= 3 && sum > 6.f * tau2 * float(m)) {
				mask[i] = 2; // foreground (2: found by this test, while the pass runs)
				added++;
			}
		}
	}
	if (added > 0)
		for (size_t i = 0; i < size_t(W) * size_t(H); i++)
			mask[i] = mask[i] != 0;
	return added;
}

} // namespace pirouette::evidence
