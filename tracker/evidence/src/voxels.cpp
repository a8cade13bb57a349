// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/voxels.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pirouette/common/log.h"

namespace pirouette::evidence {

namespace {
constexpr float kNearMm = 50.f;

typedef float V4 __attribute__((vector_size(16)));
constexpr V4 kCornerX = { 0.f, 1.f, 0.f, 1.f };
constexpr V4 kCornerY = { 0.f, 0.f, 1.f, 1.f };

inline V4 vmin(V4 a, V4 b) { return a < b ? a : b; }
inline V4 vmax(V4 a, V4 b) { return a > b ? a : b; }
inline V4 load(const float *p)
{
	V4 v;
	__builtin_memcpy(&v, p, sizeof v);
	return v;
}
inline float hmin(V4 a) { return std::min(std::min(a[0], a[1]), std::min(a[2], a[3])); }
inline float hmax(V4 a) { return std::max(std::max(a[0], a[1]), std::max(a[2], a[3])); }

// floor() for the pixel ranges here, without a libm call on baseline x86-64.
inline int roundDown(float x)
{
	if (!(x > -1e6f && x < 1e6f))
		return x > 0.f ? 1000000 : -1000000;
	const int t = int(x);
	return t - int(float(t) > x);
}
} // namespace

void FitPoints::init(int cap)
{
	capacity = cap;
	count = 0;
	for (std::vector<float> *v : { &x, &y, &z, &weight, &var, &r, &g, &b, &hasColour })
		v->assign(size_t(cap), 0.f);
}

void VoxelSet::init(int maxVoxels, int maxFitPoints)
{
	voxels.assign(size_t(maxVoxels), Voxel{});
	fit.init(maxFitPoints);
	count = 0;
	overflow = 0;
}

Status VoxelCarver::init(const common::Rig &rig, const VoxelConfig &config)
{
	const int n = rig.cameraCount();
	if (n < 1 || n > kMaxCameras)
		return Status::error(-E2BIG, "voxels: camera count outside [1, kMaxCameras]");
	if (config.levels < 1 || config.levels > kMaxLevels)
		return Status::error(-EINVAL, "voxels: levels outside [1, kMaxLevels]");
	if (!(config.finestMm > 0.f))
		return Status::error(-EINVAL, "voxels: finestMm must be > 0");
	if (config.maxVoxels < 1 || config.maxVoxels > kMaxVoxels)
		return Status::error(-E2BIG, "voxels: maxVoxels outside [1, kMaxVoxels]");
	if (config.fitLevel < 0 || config.fitLevel >= config.levels)
		return Status::error(-EINVAL, "voxels: fitLevel outside [0, levels)");
	if (config.maxEmptyVotes < 0 || config.minViews < 1 || config.minViews > n)
		return Status::error(-EINVAL, "voxels: bad consistency rule (maxEmptyVotes, minViews)");
	if (config.zShift < 0 || config.zShift > 4)
		return Status::error(-EINVAL, "voxels: zShift outside [0, 4]");
	config_ = config;
	cameraCount_ = n;
	rootSize_ = 1 << (config.levels - 1);
	rootMm_ = config.finestMm * float(rootSize_);
	for (int a = 0; a < 3; a++) {
		originMm_[a] = float(rig.volume.minMm[a]);
		const double extent = rig.volume.maxMm[a] - rig.volume.minMm[a];
		roots_[a] = int(std::ceil(extent / double(rootMm_)));
		if (roots_[a] < 1 || int64_t(roots_[a]) * rootSize_ > std::numeric_limits<int16_t>::max())
			return Status::error(-E2BIG, "voxels: capture volume too large for int16 finest indices");
	}

	for (int c = 0; c < n; c++) {
		const common::CameraCalibration &cal = rig.cameras[size_t(c)];
		const common::Projector p = cal.projector();
		Cam &cam = cams_[c];
		cam.width = p.width;
		cam.height = p.height;
		if (p.width <= 0 || p.height <= 0 || p.width * p.height > kMaxImagePixels)
			return Status::error(-E2BIG, "voxels: image size outside (0, kMaxImagePixels]");
		const size_t pixels = size_t(p.width) * size_t(p.height);
		cam.identityMap = p.k1 == 0.f && p.k2 == 0.f && p.p1 == 0.f && p.p2 == 0.f && p.k3 == 0.f;
		cam.map.assign(cam.identityMap ? 0 : pixels, -1);
		if (!cam.identityMap) {
			for (int v = 0; v < p.height; v++) {
				for (int u = 0; u < p.width; u++) {
					const float yn = (float(v) - p.cy) / p.fy;
					const float xn = (float(u) - p.cx - p.skew * yn) / p.fx;
					float ud, vd;
					p.distort(xn, yn, ud, vd);
					const int si = int(std::floor(ud + 0.5f));
					const int sj = int(std::floor(vd + 0.5f));
					if (si >= 0 && sj >= 0 && si < p.width && sj < p.height)
						cam.map[size_t(v) * size_t(p.width) + size_t(u)] = sj * p.width + si;
				}
			}
		}
		cam.integral.assign(size_t(p.width + 1) * size_t(p.height + 1), 0);
		cam.zw = (p.width + (1 << config.zShift) - 1) >> config.zShift;
		cam.zh = (p.height + (1 << config.zShift) - 1) >> config.zShift;
		cam.zbuf.assign(size_t(cam.zw) * size_t(cam.zh), 0.f);
		cam.voxelPixel.assign(size_t(config.maxVoxels), -1);
		cam.voxelDepth.assign(size_t(config.maxVoxels), 0.f);

		// P = K [R | T], rows: fx*r0 + s*r1 + cx*r2; fy*r1 + cy*r2; r2.
		float P[3][4];
		for (int a = 0; a < 3; a++) {
			P[0][a] = p.fx * p.r[a] + p.skew * p.r[3 + a] + p.cx * p.r[6 + a];
			P[1][a] = p.fy * p.r[3 + a] + p.cy * p.r[6 + a];
			P[2][a] = p.r[6 + a];
		}
		P[0][3] = p.fx * p.t[0] + p.skew * p.t[1] + p.cx * p.t[2];
		P[1][3] = p.fy * p.t[1] + p.cy * p.t[2];
		P[2][3] = p.t[2];
		for (int r = 0; r < 3; r++) {
			cam.base[r] =
				P[r][0] * originMm_[0] + P[r][1] * originMm_[1] + P[r][2] * originMm_[2] + P[r][3];
			cam.dx[r] = config.finestMm * P[r][0];
			cam.dy[r] = config.finestMm * P[r][1];
			cam.dz[r] = config.finestMm * P[r][2];
		}
		for (int l = 0; l < config.levels; l++) {
			const float e = float(1 << l);
			for (int q = 0; q < 4; q++) {
				const float cx = e * kCornerX[q], cy = e * kCornerY[q];
				for (int r = 0; r < 3; r++) {
					cam.corner[l][r][q] = cx * cam.dx[r] + cy * cam.dy[r];
					cam.corner[l][3 + r][q] = cam.corner[l][r][q] + e * cam.dz[r];
				}
			}
		}
	}
	PLOG(Tracker, Info, "voxels: %d cameras, roots %dx%dx%d of %.0f mm, finest %.0f mm", n, roots_[0], roots_[1],
	     roots_[2], double(rootMm_), double(config.finestMm));
	return Status::ok();
}

void VoxelCarver::initOutput(VoxelSet &out) const
{
	// A fit point per occupied fit cell, plus the split of whole cells: the
	// same bound as the voxels themselves times the largest split.
	out.init(config_.maxVoxels, config_.maxVoxels);
	out.finestMm = config_.finestMm;
	for (int a = 0; a < 3; a++)
		out.originMm[a] = originMm_[a];
}

void VoxelCarver::buildIntegral(Cam &cam, const uint8_t *mask)
{
	const int W = cam.width, H = cam.height;
	const size_t stride = size_t(W) + 1;
	int32_t *ii = cam.integral.data();
	for (int y = 0; y < H; y++) {
		int32_t rowSum = 0;
		const int32_t *above = ii + size_t(y) * stride + 1;
		int32_t *cur = ii + size_t(y + 1) * stride + 1;
		const size_t o = size_t(y) * size_t(W);
		if (cam.identityMap) {
			for (int x = 0; x < W; x++) {
				rowSum += mask[o + x] != 0;
				cur[x] = above[x] + rowSum;
			}
		} else {
			const int32_t *map = cam.map.data() + o;
			for (int x = 0; x < W; x++) {
				const int32_t s = map[x];
				rowSum += (s >= 0) && mask[s] != 0;
				cur[x] = above[x] + rowSum;
			}
		}
	}
}

void VoxelCarver::emit(int i, int j, int k, int size, uint8_t flags, VoxelSet &out)
{
	if (out.count >= int(out.voxels.size())) {
		out.overflow++;
		return;
	}
	Voxel &v = out.voxels[size_t(out.count++)];
	v.ix = int16_t(i);
	v.iy = int16_t(j);
	v.iz = int16_t(k);
	v.size = uint8_t(size);
	v.flags = flags;
	v.rgb[0] = v.rgb[1] = v.rgb[2] = 0;
	v.views = 0;
	out.occupiedFinest += uint64_t(size) * uint64_t(size) * uint64_t(size);
}

void VoxelCarver::visit(int i, int j, int k, int size, VoxelSet &out)
{
	stats_.cellsTested++;
	const bool finest = size == 1;
	const int level = __builtin_ctz(unsigned(size));
	const float fi = float(i), fj = float(j), fk = float(k);
	int seen = 0, empty = 0, partial = 0;
	// Start with the camera that carved the last cell: neighbouring cells
	// are mostly carved by the same view, so the early exit comes sooner.
	const int first = lastCarver_;
	int t = 0;
	for (; t < usableCount_; t++) {
		int n = first + t;
		if (n >= usableCount_)
			n -= usableCount_;
		const Cam &c = cams_[usable_[n]];
		// Homogeneous corners h = h0 + offset, four at a time with GCC
		// vector extensions (SSE on x86, NEON on ARM): the near face
		// (z offset 0) and the far face (z offset = cell edge); the
		// offsets per level are precomputed at init.
		const float h0z = c.base[2] + fi * c.dx[2] + fj * c.dy[2] + fk * c.dz[2];
		const V4 az = h0z + load(c.corner[level][2]), bz = h0z + load(c.corner[level][5]);
		if (hmin(vmin(az, bz)) < kNearMm)
			continue; // no vote: the cell straddles the camera plane
		const float h0x = c.base[0] + fi * c.dx[0] + fj * c.dy[0] + fk * c.dz[0];
		const float h0y = c.base[1] + fi * c.dx[1] + fj * c.dy[1] + fk * c.dz[1];
		const V4 ia = 1.f / az, ib = 1.f / bz;
		const V4 ua = (h0x + load(c.corner[level][0])) * ia, ub = (h0x + load(c.corner[level][3])) * ib;
		const V4 va = (h0y + load(c.corner[level][1])) * ia, vb = (h0y + load(c.corner[level][4])) * ib;
		// Pixel rounding: +0.5, and floor as a truncation of a positive
		// value (+1024). Below -1024 px it is off by one, but such a value
		// is clamped to 0 or means "outside" either way.
		int x0 = int(hmin(vmin(ua, ub)) + 1024.5f) - 1024, x1 = int(hmax(vmax(ua, ub)) + 1024.5f) - 1024;
		int y0 = int(hmin(vmin(va, vb)) + 1024.5f) - 1024, y1 = int(hmax(vmax(va, vb)) + 1024.5f) - 1024;
		if (x1 < 0 || y1 < 0 || x0 >= c.width || y0 >= c.height)
			continue; // outside this camera's view: no vote
		x0 = std::max(x0, 0);
		y0 = std::max(y0, 0);
		x1 = std::min(x1, c.width - 1);
		y1 = std::min(y1, c.height - 1);
		const size_t stride = size_t(c.width) + 1;
		const int32_t *ii = c.integral.data();
		const int32_t sum = ii[size_t(y1 + 1) * stride + size_t(x1 + 1)] -
				    ii[size_t(y0) * stride + size_t(x1 + 1)] -
				    ii[size_t(y1 + 1) * stride + size_t(x0)] + ii[size_t(y0) * stride + size_t(x0)];
		const int32_t area = (x1 - x0 + 1) * (y1 - y0 + 1);
		seen++;
		bool isEmpty;
		if (finest) {
			isEmpty = float(sum) < config_.finestFill * float(area);
		} else {
			isEmpty = sum == 0;
			partial += sum != 0 && sum < area;
		}
		if (isEmpty && ++empty > config_.maxEmptyVotes) {
			lastCarver_ = n;
			stats_.cameraTests += uint32_t(t + 1);
			return; // carved
		}
	}
	stats_.cameraTests += uint32_t(t);
	if (seen < config_.minViews)
		return;
	if (finest) {
		emit(i, j, k, 1, kVoxelSurface, out);
		return;
	}
	if (partial == 0) {
		stats_.fullCells++;
		emit(i, j, k, size, 0, out);
		return;
	}
	const int h = size / 2;
	for (int child = 0; child < 8; child++)
		visit(i + (child & 1) * h, j + ((child >> 1) & 1) * h, k + (child >> 2) * h, h, out);
}

void VoxelCarver::colour(std::span<const ImageView> images, VoxelSet &out)
{
	const int zs = config_.zShift;
	for (int n = 0; n < usableCount_; n++) {
		Cam &c = cams_[usable_[n]];
		std::fill(c.zbuf.begin(), c.zbuf.end(), std::numeric_limits<float>::max());
	}
	// Pass 1: nearest surface voxel per coarse pixel and camera; the pixel
	// and depth of every voxel are kept for pass 2.
	for (int vi = 0; vi < out.count; vi++) {
		const Voxel &v = out.voxels[size_t(vi)];
		if (!(v.flags & kVoxelSurface))
			continue;
		const float fi = float(v.ix) + 0.5f, fj = float(v.iy) + 0.5f, fk = float(v.iz) + 0.5f;
		for (int n = 0; n < usableCount_; n++) {
			Cam &c = cams_[usable_[n]];
			int32_t &pix = c.voxelPixel[size_t(vi)];
			pix = -1;
			const float hz = c.base[2] + fi * c.dx[2] + fj * c.dy[2] + fk * c.dz[2];
			if (hz < kNearMm)
				continue;
			const float inv = 1.f / hz;
			const int u = roundDown((c.base[0] + fi * c.dx[0] + fj * c.dy[0] + fk * c.dz[0]) * inv + 0.5f);
			const int w = roundDown((c.base[1] + fi * c.dx[1] + fj * c.dy[1] + fk * c.dz[1]) * inv + 0.5f);
			if (u < 0 || w < 0 || u >= c.width || w >= c.height)
				continue;
			pix = w * c.width + u;
			c.voxelDepth[size_t(vi)] = hz;
			float &z = c.zbuf[size_t(w >> zs) * size_t(c.zw) + size_t(u >> zs)];
			z = std::min(z, hz);
		}
	}
	// Pass 2: average the colour of the cameras where the voxel is in front.
	const float tol = config_.depthTolMm;
	for (int vi = 0; vi < out.count; vi++) {
		Voxel &v = out.voxels[size_t(vi)];
		if (!(v.flags & kVoxelSurface))
			continue;
		int sum[3] = { 0, 0, 0 }, views = 0;
		for (int n = 0; n < usableCount_; n++) {
			const int ci = usable_[n];
			if (size_t(ci) >= images.size() || images[size_t(ci)].data == nullptr)
				continue;
			const Cam &c = cams_[ci];
			int src = c.voxelPixel[size_t(vi)];
			if (src < 0)
				continue;
			const int u = src % c.width, w = src / c.width;
			if (c.voxelDepth[size_t(vi)] > c.zbuf[size_t(w >> zs) * size_t(c.zw) + size_t(u >> zs)] + tol)
				continue;
			if (!c.identityMap) {
				src = c.map[size_t(src)];
				if (src < 0)
					continue;
			}
			const ImageView &im = images[size_t(ci)];
			const uint8_t *px =
				im.data + size_t(src / c.width) * size_t(im.stride) + size_t(src % c.width) * 3;
			sum[0] += px[0];
			sum[1] += px[1];
			sum[2] += px[2];
			views++;
		}
		if (views > 0) {
			for (int a = 0; a < 3; a++)
				v.rgb[a] = uint8_t(sum[a] / views);
			v.views = uint8_t(views);
			v.flags |= kVoxelColoured;
		}
	}
}

void VoxelCarver::buildFitPoints(VoxelSet &out)
{
	FitPoints &fp = out.fit;
	fp.count = 0;
	const int F = config_.fitLevel;
	const int fs = 1 << F;
	const float f = config_.finestMm;
	const float fitVar = (float(fs) * f) * (float(fs) * f) / 12.f;
	const float finestVar = f * f / 12.f;

	// Open group accumulators (voxels of one fit cell are contiguous in the
	// depth-first output order).
	int key[3] = { -1, -1, -1 };
	double W = 0, sx = 0, sy = 0, sz = 0, sq = 0;
	float cr = 0, cg = 0, cb = 0;
	int coloured = 0;
	auto close = [&]() {
		if (W <= 0.0 || fp.count >= fp.capacity)
			return;
		const int p = fp.count++;
		const double mx = sx / W, my = sy / W, mz = sz / W;
		const double spread = (sq / W - (mx * mx + my * my + mz * mz)) / 3.0;
		fp.x[size_t(p)] = float(mx);
		fp.y[size_t(p)] = float(my);
		fp.z[size_t(p)] = float(mz);
		fp.weight[size_t(p)] = float(W);
		fp.var[size_t(p)] = float(std::max(spread, 0.0)) + finestVar;
		fp.hasColour[size_t(p)] = coloured > 0 ? 1.f : 0.f;
		const float ic = coloured > 0 ? 1.f / (255.f * float(coloured)) : 0.f;
		fp.r[size_t(p)] = cr * ic;
		fp.g[size_t(p)] = cg * ic;
		fp.b[size_t(p)] = cb * ic;
	};
	for (int vi = 0; vi < out.count; vi++) {
		const Voxel &v = out.voxels[size_t(vi)];
		float x, y, z;
		out.centre(v, x, y, z);
		if (v.size > fs) {
			close();
			W = 0;
			key[0] = -1;
			// Split a whole cell into fit cells so one blob does not take
			// all of it.
			const int m = v.size / fs;
			const float x0 = out.originMm[0] + f * float(v.ix), y0 = out.originMm[1] + f * float(v.iy),
				    z0 = out.originMm[2] + f * float(v.iz);
			const float step = float(fs) * f;
			for (int a = 0; a < m; a++)
				for (int b = 0; b < m; b++)
					for (int c = 0; c < m; c++) {
						if (fp.count >= fp.capacity)
							break;
						const int p = fp.count++;
						fp.x[size_t(p)] = x0 + step * (float(a) + 0.5f);
						fp.y[size_t(p)] = y0 + step * (float(b) + 0.5f);
						fp.z[size_t(p)] = z0 + step * (float(c) + 0.5f);
						fp.weight[size_t(p)] = float(fs * fs * fs);
						fp.var[size_t(p)] = fitVar;
						fp.hasColour[size_t(p)] = 0.f;
						fp.r[size_t(p)] = fp.g[size_t(p)] = fp.b[size_t(p)] = 0.f;
					}
			continue;
		}
		const int kx = v.ix >> F, ky = v.iy >> F, kz = v.iz >> F;
		if (kx != key[0] || ky != key[1] || kz != key[2]) {
			close();
			key[0] = kx;
			key[1] = ky;
			key[2] = kz;
			W = sx = sy = sz = sq = 0;
			cr = cg = cb = 0;
			coloured = 0;
		}
		const double w = double(v.size) * v.size * v.size;
		W += w;
		sx += w * x;
		sy += w * y;
		sz += w * z;
		sq += w * (double(x) * x + double(y) * y + double(z) * z);
		if (v.flags & kVoxelColoured) {
			cr += v.rgb[0];
			cg += v.rgb[1];
			cb += v.rgb[2];
			coloured++;
		}
	}
	close();
}

Status VoxelCarver::step(std::span<const uint8_t *const> masks, std::span<const ImageView> images, VoxelSet &out)
{
	stats_ = VoxelStats{};
	out.count = 0;
	out.overflow = 0;
	out.occupiedFinest = 0;
	out.fit.count = 0;
	usableCount_ = 0;
	for (int c = 0; c < cameraCount_; c++) {
		const uint8_t *m = size_t(c) < masks.size() ? masks[size_t(c)] : nullptr;
		cams_[c].usable = m != nullptr;
		if (!m)
			continue;
		buildIntegral(cams_[c], m);
		usable_[usableCount_++] = c;
	}
	out.camerasUsed = usableCount_;
	lastCarver_ = 0;
	if (usableCount_ < config_.minViews)
		return Status::error(-ENODATA, "voxels: fewer usable cameras than minViews");

	for (int k = 0; k < roots_[2]; k++)
		for (int j = 0; j < roots_[1]; j++)
			for (int i = 0; i < roots_[0]; i++)
				visit(i * rootSize_, j * rootSize_, k * rootSize_, rootSize_, out);
	for (int vi = 0; vi < out.count; vi++)
		stats_.surfaceVoxels += (out.voxels[size_t(vi)].flags & kVoxelSurface) != 0;
	colour(images, out);
	buildFitPoints(out);
	if (out.overflow > 0)
		return Status::error(-ENOSPC, "voxels: more occupied cells than maxVoxels");
	return Status::ok();
}

} // namespace pirouette::evidence
