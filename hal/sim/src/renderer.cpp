// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "pirouette/sim/random.h"

namespace pirouette::sim {
namespace {

constexpr int kShadowCells = ShadowMap::kCells;
constexpr float kShadowExtentMm = ShadowMap::kExtentMm;
constexpr float kShadowCellMm = 2.f * kShadowExtentMm / kShadowCells;
constexpr int kNoiseTable = 1 << 16;
constexpr float kInf = std::numeric_limits<float>::infinity();

inline float dot3(const float *a, const float *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

inline void mat3vec(const float *m, const float *v, float *out)
{
	out[0] = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
	out[1] = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
	out[2] = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
}

// Smooth value noise on a lattice of `cell` mm, in [0, 1).
float valueNoise(uint64_t seed, float x, float y, float cell)
{
	const float fx = x / cell, fy = y / cell;
	const float x0 = std::floor(fx), y0 = std::floor(fy);
	const float tx = fx - x0, ty = fy - y0;
	auto h = [&](float i, float j) {
		return static_cast<float>(hashUniform(seed, 7, static_cast<uint64_t>(static_cast<int64_t>(i)),
						      static_cast<uint64_t>(static_cast<int64_t>(j))));
	};
	const float sx = tx * tx * (3.f - 2.f * tx), sy = ty * ty * (3.f - 2.f * ty);
	const float a = h(x0, y0) + (h(x0 + 1, y0) - h(x0, y0)) * sx;
	const float b = h(x0, y0 + 1) + (h(x0 + 1, y0 + 1) - h(x0, y0 + 1)) * sx;
	return a + (b - a) * sy;
}

// Procedural room texture at world point p on surface `surface`
// (0 floor, 1..4 walls, 5 ceiling); `u` runs along the wall.
void roomColour(uint64_t seed, int surface, float u, float y, float z, float *rgb)
{
	if (surface == 0) {
		// Wooden floor: planks 180 mm wide along x, staggered joints, grain.
		const float plank = std::floor(z / 180.f);
		const float offset =
			static_cast<float>(hashUniform(seed, 11, static_cast<uint64_t>(static_cast<int64_t>(plank)))) *
			1200.f;
		const float along = u + offset;
		const float seg = std::floor(along / 1200.f);
		const float tone =
			static_cast<float>(hashUniform(seed, 12, static_cast<uint64_t>(static_cast<int64_t>(plank)),
						       static_cast<uint64_t>(static_cast<int64_t>(seg))));
		const float grain = valueNoise(seed + 1, along, z * 6.f, 60.f);
		const float fine = valueNoise(seed + 2, u, z, 25.f);
		const bool joint = std::fmod(std::fabs(z), 180.f) < 8.f || std::fmod(std::fabs(along), 1200.f) < 8.f;
		const float base = joint ? 0.55f : 0.85f + 0.25f * tone + 0.2f * grain + 0.1f * fine;
		rgb[0] = 150.f * base;
		rgb[1] = 112.f * base;
		rgb[2] = 78.f * base;
		return;
	}
	if (surface == 5) {
		const float n = valueNoise(seed + 3, u, z, 300.f);
		rgb[0] = rgb[1] = rgb[2] = 200.f + 20.f * n;
		return;
	}
	static const float kWall[4][3] = {
		{ 170.f, 185.f, 205.f },
		{ 205.f, 195.f, 170.f },
		{ 165.f, 190.f, 170.f },
		{ 210.f, 205.f, 200.f },
	};
	const float *w = kWall[surface - 1];
	float k = 0.9f + 0.12f * valueNoise(seed + 4 + surface, u, y, 400.f) + 0.06f * valueNoise(seed + 9, u, y, 40.f);
	// Panels 900 mm wide with slightly different brightness.
	const float panel = std::floor(u / 900.f);
	k *= 0.92f + 0.12f * static_cast<float>(hashUniform(seed, 13 + surface,
							    static_cast<uint64_t>(static_cast<int64_t>(panel))));
	float c[3] = { w[0] * k, w[1] * k, w[2] * k };
	if (y < 120.f) { // skirting board
		c[0] = 70.f;
		c[1] = 60.f;
		c[2] = 55.f;
	}
	// One poster per panel, some panels only.
	const float local = u - panel * 900.f;
	if (hashUniform(seed, 20 + surface, static_cast<uint64_t>(static_cast<int64_t>(panel))) < 0.4 &&
	    local > 200.f && local < 700.f && y > 1100.f && y < 1800.f) {
		const uint64_t hsh = hashKey(seed, 30 + surface, static_cast<uint64_t>(static_cast<int64_t>(panel)));
		c[0] = static_cast<float>(40 + (hsh & 0xbf));
		c[1] = static_cast<float>(40 + ((hsh >> 8) & 0xbf));
		c[2] = static_cast<float>(40 + ((hsh >> 16) & 0xbf));
		if (std::fmod(y, 120.f) < 30.f) {
			c[0] *= 0.6f;
			c[1] *= 0.6f;
			c[2] *= 0.6f;
		}
	}
	(void)z;
	rgb[0] = c[0];
	rgb[1] = c[1];
	rgb[2] = c[2];
}

} // namespace

bool CameraRenderer::init(const common::CameraCalibration &cam, const RenderParams &params)
{
	width_ = cam.imageWidth;
	height_ = cam.imageHeight;
	if (width_ <= 0 || height_ <= 0)
		return false;
	params_ = params;
	proj_ = cam.projector();
	const size_t n = static_cast<size_t>(width_) * height_;
	rays_.assign(n * 3, 0.f);
	background_.assign(n * 3, 0);
	bgDepth_.assign(n, kInf);
	zbuf_.assign(n, kInf);
	ownShadow_.darkening.assign(kShadowCells * kShadowCells, 0.f);
	floorPix_.clear();
	floorXZ_.clear();

	const Eigen::Matrix3d Rt = cam.R.transpose();
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			rw_[3 * i + j] = static_cast<float>(Rt(i, j));
	const Eigen::Vector3d C = cam.centreWorld();
	const Eigen::Vector3d L = Eigen::Vector3d(0.3, 1.0, 0.25).normalized();
	const Eigen::Vector3d Lc = cam.R * L;
	for (int i = 0; i < 3; ++i)
		lightCam_[i] = static_cast<float>(Lc[i]);

	const double H = params.roomHalfSizeMm, top = params.roomHeightMm;
	for (int v = 0; v < height_; ++v) {
		for (int u = 0; u < width_; ++u) {
			const size_t idx = static_cast<size_t>(v) * width_ + u;
			const Eigen::Vector2d xn = cam.undistort(Eigen::Vector2d(u, v));
			const Eigen::Vector3d dc = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
			for (int k = 0; k < 3; ++k)
				rays_[3 * idx + k] = static_cast<float>(dc[k]);
			const Eigen::Vector3d dw = Rt * dc;
			// Nearest room surface along the ray.
			double best = 1e12;
			int surface = -1;
			auto consider = [&](double t, int s) {
				if (t > 1e-6 && t < best) {
					best = t;
					surface = s;
				}
			};
			if (dw.y() < 0)
				consider(-C.y() / dw.y(), 0);
			if (dw.y() > 0)
				consider((top - C.y()) / dw.y(), 5);
			if (dw.x() > 0)
				consider((H - C.x()) / dw.x(), 1);
			if (dw.x() < 0)
				consider((-H - C.x()) / dw.x(), 3);
			if (dw.z() > 0)
				consider((H - C.z()) / dw.z(), 2);
			if (dw.z() < 0)
				consider((-H - C.z()) / dw.z(), 4);
			float rgb[3] = { 0.f, 0.f, 0.f };
			if (surface >= 0) {
				const Eigen::Vector3d P = C + best * dw;
				float along = 0.f;
				switch (surface) {
				case 0:
				case 5:
					along = static_cast<float>(P.x());
					break;
				case 1:
				case 3:
					along = static_cast<float>(P.z() + 10000.0);
					break;
				default:
					along = static_cast<float>(P.x() + 10000.0);
					break;
				}
				roomColour(params.backgroundSeed, surface, along, static_cast<float>(P.y()),
					   static_cast<float>(P.z()), rgb);
				bgDepth_[idx] = static_cast<float>(best * dc.z());
				if (surface == 0 && std::fabs(P.x()) < kShadowExtentMm &&
				    std::fabs(P.z()) < kShadowExtentMm) {
					floorPix_.push_back(static_cast<int32_t>(idx));
					// Stored in shadow-map cell units (saves a divide per pixel per frame).
					floorXZ_.push_back(
						static_cast<float>((P.x() + kShadowExtentMm) / kShadowCellMm - 0.5));
					floorXZ_.push_back(
						static_cast<float>((P.z() + kShadowExtentMm) / kShadowCellMm - 0.5));
				}
			}
			for (int k = 0; k < 3; ++k)
				background_[3 * idx + k] = static_cast<uint8_t>(std::clamp(rgb[k] + 0.5f, 0.f, 255.f));
		}
	}
	noise_.resize(kNoiseTable);
	noiseScaled_.assign(kNoiseTable, 0);
	scaledSigma_ = 0.f;
	for (int i = 0; i < kNoiseTable; ++i)
		noise_[i] = static_cast<float>(hashGaussian(params.backgroundSeed, 99, static_cast<uint64_t>(i)));
	return true;
}

void ShadowMap::build(const Scene &scene, float strength)
{
	darkening.assign(kShadowCells * kShadowCells, 0.f);
	i0 = j0 = kShadowCells;
	i1 = j1 = -1;
	// Light mostly from above: each body part darkens the floor below it with
	// a Gaussian footprint that widens and fades with height (soft shadow).
	auto splat = [&](float x, float y, float z, float r) {
		if (y < -r)
			return;
		const float h = std::max(y, 0.f);
		const float sigma = 0.7f * r + 0.18f * h;
		const float amp = strength * std::exp(-h / 1100.f) * std::min(1.f, r / sigma);
		const float cxf = (x + kShadowExtentMm) / kShadowCellMm - 0.5f;
		const float czf = (z + kShadowExtentMm) / kShadowCellMm - 0.5f;
		const float rad = 2.5f * sigma / kShadowCellMm;
		const int a0 = std::max(0, static_cast<int>(std::floor(cxf - rad)));
		const int a1 = std::min(kShadowCells - 1, static_cast<int>(std::ceil(cxf + rad)));
		const int b0 = std::max(0, static_cast<int>(std::floor(czf - rad)));
		const int b1 = std::min(kShadowCells - 1, static_cast<int>(std::ceil(czf + rad)));
		if (a0 > a1 || b0 > b1)
			return;
		const float inv = kShadowCellMm * kShadowCellMm / (2.f * sigma * sigma);
		for (int j = b0; j <= b1; ++j)
			for (int i = a0; i <= a1; ++i) {
				const float dx = i - cxf, dz = j - czf;
				darkening[j * kShadowCells + i] += amp * std::exp(-(dx * dx + dz * dz) * inv);
			}
		i0 = std::min(i0, a0);
		i1 = std::max(i1, a1);
		j0 = std::min(j0, b0);
		j1 = std::max(j1, b1);
	};
	for (int p = 0; p < scene.count; ++p) {
		const Primitive &q = scene.prims[p];
		if (!q.castsShadow)
			continue;
		if (q.kind == Primitive::Kind::Capsule) {
			const float d[3] = { q.b[0] - q.a[0], q.b[1] - q.a[1], q.b[2] - q.a[2] };
			const float len = std::sqrt(dot3(d, d));
			const int steps = 1 + static_cast<int>(len / (1.5f * q.radii[0] + 1.f));
			for (int s = 0; s <= steps; ++s) {
				const float t = static_cast<float>(s) / steps;
				splat(q.a[0] + t * d[0], q.a[1] + t * d[1], q.a[2] + t * d[2],
				      q.radii[0] / std::sqrt(1.f + steps * 0.3f));
			}
		} else {
			// Horizontal extent of the ellipsoid: the largest radius whose axis is not vertical.
			float r = 0.f;
			for (int k = 0; k < 3; ++k)
				r = std::max(r,
					     q.radii[k] * std::sqrt(std::max(0.f, 1.f - q.axes[3 * k + 1] *
												  q.axes[3 * k + 1])));
			splat(q.a[0], q.a[1], q.a[2], r);
		}
	}
	for (float &s : darkening)
		s = std::min(s, 0.85f);
}

void CameraRenderer::shadeFloor(const ShadowMap &map, uint8_t *rgb)
{
	if (map.empty())
		return;
	// Floor points outside the map's non-zero box are skipped cheaply.
	const float lo0 = static_cast<float>(map.i0) - 1.f, hi0 = static_cast<float>(map.i1) + 1.f;
	const float lo1 = static_cast<float>(map.j0) - 1.f, hi1 = static_cast<float>(map.j1) + 1.f;
	const float *dk = map.darkening.data();
	const size_t nf = floorPix_.size();
	for (size_t k = 0; k < nf; ++k) {
		const float fx = floorXZ_[2 * k];
		if (fx < lo0 || fx > hi0)
			continue;
		const float fz = floorXZ_[2 * k + 1];
		if (fz < lo1 || fz > hi1)
			continue;
		const int i = std::clamp(static_cast<int>(std::floor(fx)), 0, kShadowCells - 2);
		const int j = std::clamp(static_cast<int>(std::floor(fz)), 0, kShadowCells - 2);
		const float tx = std::clamp(fx - i, 0.f, 1.f), tz = std::clamp(fz - j, 0.f, 1.f);
		const float *m = &dk[j * kShadowCells + i];
		const float s = (m[0] * (1 - tx) + m[1] * tx) * (1 - tz) +
				(m[kShadowCells] * (1 - tx) + m[kShadowCells + 1] * tx) * tz;
		if (s < 0.004f)
			continue;
		const float keep = 1.f - s;
		uint8_t *px = rgb + 3 * static_cast<size_t>(floorPix_[k]);
		px[0] = static_cast<uint8_t>(px[0] * keep);
		px[1] = static_cast<uint8_t>(px[1] * keep);
		px[2] = static_cast<uint8_t>(px[2] * keep);
	}
}

void CameraRenderer::drawPrimitive(const Primitive &p, uint8_t *rgb, uint8_t *mask)
{
	// Bounding sphere, camera frame.
	float centreW[3], bound;
	if (p.kind == Primitive::Kind::Capsule) {
		const float d[3] = { p.b[0] - p.a[0], p.b[1] - p.a[1], p.b[2] - p.a[2] };
		for (int k = 0; k < 3; ++k)
			centreW[k] = 0.5f * (p.a[k] + p.b[k]);
		bound = 0.5f * std::sqrt(dot3(d, d)) + p.radii[0];
	} else {
		memcpy(centreW, p.a, sizeof(centreW));
		bound = std::max({ p.radii[0], p.radii[1], p.radii[2] });
	}
	float c[3];
	proj_.toCamera(centreW[0], centreW[1], centreW[2], c[0], c[1], c[2]);
	if (c[2] + bound < proj_.nearMm)
		return;
	int u0 = 0, u1 = width_ - 1, v0 = 0, v1 = height_ - 1;
	if (c[2] - bound > proj_.nearMm) {
		float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
		for (int k = 0; k < 8; ++k) {
			const float x = c[0] + ((k & 1) ? bound : -bound);
			const float y = c[1] + ((k & 2) ? bound : -bound);
			const float z = c[2] + ((k & 4) ? bound : -bound);
			float u, v;
			proj_.distort(x / z, y / z, u, v);
			umin = std::min(umin, u);
			umax = std::max(umax, u);
			vmin = std::min(vmin, v);
			vmax = std::max(vmax, v);
		}
		u0 = std::max(0, static_cast<int>(std::floor(umin)) - 2);
		u1 = std::min(width_ - 1, static_cast<int>(std::ceil(umax)) + 2);
		v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 2);
		v1 = std::min(height_ - 1, static_cast<int>(std::ceil(vmax)) + 2);
		if (u0 > u1 || v0 > v1)
			return;
	}
	const float amb = params_.ambient, dif = 1.f - params_.ambient;
	const uint8_t maskValue = p.subject ? 255 : 0;
	if (p.kind == Primitive::Kind::Capsule) {
		float a[3], b[3];
		proj_.toCamera(p.a[0], p.a[1], p.a[2], a[0], a[1], a[2]);
		proj_.toCamera(p.b[0], p.b[1], p.b[2], b[0], b[1], b[2]);
		const float r = p.radii[0], r2 = r * r;
		const float ba[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
		const float oa[3] = { -a[0], -a[1], -a[2] }; // ray origin is the camera centre
		const float ob[3] = { -b[0], -b[1], -b[2] };
		const float baba = dot3(ba, ba), baoa = dot3(ba, oa), oaoa = dot3(oa, oa), obob = dot3(ob, ob);
		const float ibaba = baba > 0.f ? 1.f / baba : 0.f;
		for (int v = v0; v <= v1; ++v) {
			for (int u = u0; u <= u1; ++u) {
				const size_t idx = static_cast<size_t>(v) * width_ + u;
				const float *rd = &rays_[3 * idx];
				// Ray-capsule intersection (cylinder body, then the hemispherical caps).
				const float bard = dot3(ba, rd), rdoa = dot3(rd, oa);
				const float qa = baba - bard * bard;
				const float qb = baba * rdoa - baoa * bard;
				const float qc = baba * oaoa - baoa * baoa - r2 * baba;
				float t = -1.f;
				const float h = qb * qb - qa * qc;
				if (h >= 0.f && qa > 1e-12f) {
					const float tc = (-qb - std::sqrt(h)) / qa;
					const float y = baoa + tc * bard;
					if (y > 0.f && y < baba) {
						t = tc;
					} else {
						const bool capA = y <= 0.f;
						const float *oc = capA ? oa : ob;
						const float bq = dot3(rd, oc);
						const float cq = (capA ? oaoa : obob) - r2;
						const float hq = bq * bq - cq;
						if (hq > 0.f)
							t = -bq - std::sqrt(hq);
					}
				} else if (qa <= 1e-12f) {
					// Looking straight down the axis: the nearer cap.
					const float *oc = dot3(rd, ba) > 0.f ? oa : ob;
					const float bq = dot3(rd, oc);
					const float hq = bq * bq - (dot3(oc, oc) - r2);
					if (hq > 0.f)
						t = -bq - std::sqrt(hq);
				}
				if (t <= 0.f)
					continue;
				const float z = t * rd[2];
				if (z >= zbuf_[idx])
					continue;
				zbuf_[idx] = z;
				const float pt[3] = { t * rd[0], t * rd[1], t * rd[2] };
				const float pa[3] = { pt[0] - a[0], pt[1] - a[1], pt[2] - a[2] };
				const float s = std::clamp(dot3(pa, ba) * ibaba, 0.f, 1.f);
				const float nrm[3] = { pa[0] - s * ba[0], pa[1] - s * ba[1], pa[2] - s * ba[2] };
				const float lam = std::max(0.f, dot3(nrm, lightCam_)) / r;
				const float shade = amb + dif * std::min(1.f, lam);
				uint8_t *px = rgb + 3 * idx;
				px[0] = static_cast<uint8_t>(p.rgb[0] * shade);
				px[1] = static_cast<uint8_t>(p.rgb[1] * shade);
				px[2] = static_cast<uint8_t>(p.rgb[2] * shade);
				if (mask)
					mask[idx] = maskValue;
			}
		}
		return;
	}
	// Ellipsoid: in its unit-sphere space the ray is o' + t d', o' = -M c,
	// d' = M rd with M = diag(1/r) A (A: axes as rows, camera frame).
	float A[9];
	for (int k = 0; k < 3; ++k)
		mat3vec(proj_.r, &p.axes[3 * k], &A[3 * k]); // camera-frame axis = R * world axis
	float M[9];
	for (int k = 0; k < 3; ++k)
		for (int j = 0; j < 3; ++j)
			M[3 * k + j] = A[3 * k + j] / p.radii[k];
	float cam[3];
	proj_.toCamera(p.a[0], p.a[1], p.a[2], cam[0], cam[1], cam[2]);
	float o[3];
	mat3vec(M, cam, o);
	o[0] = -o[0];
	o[1] = -o[1];
	o[2] = -o[2];
	const float oo = dot3(o, o) - 1.f;
	for (int v = v0; v <= v1; ++v) {
		for (int u = u0; u <= u1; ++u) {
			const size_t idx = static_cast<size_t>(v) * width_ + u;
			const float *rd = &rays_[3 * idx];
			float d[3];
			mat3vec(M, rd, d);
			const float qa = dot3(d, d), qb = dot3(o, d);
			const float h = qb * qb - qa * oo;
			if (h < 0.f)
				continue;
			const float t = (-qb - std::sqrt(h)) / qa;
			if (t <= 0.f)
				continue;
			const float z = t * rd[2];
			if (z >= zbuf_[idx])
				continue;
			zbuf_[idx] = z;
			// Normal: gradient of the quadric, A^T diag(1/r) (o' + t d').
			const float nl[3] = { (o[0] + t * d[0]) / p.radii[0], (o[1] + t * d[1]) / p.radii[1],
					      (o[2] + t * d[2]) / p.radii[2] };
			float nrm[3];
			for (int k = 0; k < 3; ++k)
				nrm[k] = A[k] * nl[0] + A[3 + k] * nl[1] + A[6 + k] * nl[2];
			const float nn = std::sqrt(dot3(nrm, nrm));
			const float lam = nn > 0.f ? std::max(0.f, dot3(nrm, lightCam_)) / nn : 0.f;
			const float shade = amb + dif * lam;
			uint8_t *px = rgb + 3 * idx;
			px[0] = static_cast<uint8_t>(p.rgb[0] * shade);
			px[1] = static_cast<uint8_t>(p.rgb[1] * shade);
			px[2] = static_cast<uint8_t>(p.rgb[2] * shade);
			if (mask)
				mask[idx] = maskValue;
		}
	}
}

void CameraRenderer::render(const Scene &scene, uint8_t *rgb, uint8_t *mask, float gain, float noiseSigma,
			    uint64_t noiseSeed, const ShadowMap *shadow)
{
	const size_t n = static_cast<size_t>(width_) * height_;
	memcpy(rgb, background_.data(), n * 3);
	memcpy(zbuf_.data(), bgDepth_.data(), n * sizeof(float));
	if (mask)
		memset(mask, 0, n);
	if (params_.shadows && scene.count > 0) {
		if (!shadow) {
			ownShadow_.build(scene, params_.shadowStrength);
			shadow = &ownShadow_;
		}
		shadeFloor(*shadow, rgb);
	}
	for (int p = 0; p < scene.count; ++p)
		drawPrimitive(scene.prims[p], rgb, mask);
	if (gain == 1.f && noiseSigma <= 0.f)
		return;
	// Integer pass (vectorises): noise table pre-scaled to this sigma, gain in Q8.
	if (noiseSigma != scaledSigma_) {
		for (int i = 0; i < kNoiseTable; ++i)
			noiseScaled_[static_cast<size_t>(i)] = static_cast<int16_t>(
				std::lround(std::clamp(noise_[static_cast<size_t>(i)] * noiseSigma, -255.f, 255.f)));
		scaledSigma_ = noiseSigma;
	}
	const int gq = static_cast<int>(std::lround(std::clamp(gain, 0.f, 64.f) * 256.f));
	const size_t rowBytes = static_cast<size_t>(width_) * 3;
	const int16_t *nz = noiseScaled_.data();
	for (int v = 0; v < height_; ++v) {
		uint8_t *row = rgb + v * rowBytes;
		const uint32_t start =
			static_cast<uint32_t>(hashKey(noiseSeed, 5, static_cast<uint64_t>(v))) & (kNoiseTable - 1);
		// Contiguous run from `start`, wrapping once at the table end.
		size_t i = 0;
		while (i < rowBytes) {
			const size_t base = (start + i) & (kNoiseTable - 1);
			const size_t run = std::min(rowBytes - i, static_cast<size_t>(kNoiseTable) - base);
			const int16_t *nzr = nz + base;
			uint8_t *r = row + i;
			for (size_t k = 0; k < run; ++k) {
				const int val = ((r[k] * gq + 128) >> 8) + nzr[k];
				r[k] = static_cast<uint8_t>(val < 0 ? 0 : (val > 255 ? 255 : val));
			}
			i += run;
		}
	}
}

} // namespace pirouette::sim
