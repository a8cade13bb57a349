// SPDX-License-Identifier: Apache-2.0
#pragma once

// A tiny synthetic rig for the evidence tests and benchmark: a body of 11
// ellipsoids (one per bone) doing jumping jacks, ray-cast into N pinhole
// cameras (with a little barrel distortion) over a textured floor and wall,
// with soft shadows under the body, sensor noise and a global illumination
// gain. Everything is generated in memory (no committed images); the true
// masks and the true occupied volume come for free.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pirouette/common/rig.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/evidence/silhouette.h"
#include "pirouette/evidence/voxels.h"

namespace pirouette::evidence::testing {

struct Part {
	int bone;
	Eigen::Vector3f centre; // bone frame, mm
	Eigen::Vector3f semi;   // semi-axes, mm
	Eigen::Vector3f colour; // RGB [0, 1]
};

inline constexpr int kBones = 11;

inline std::vector<Part> makeParts()
{
	const Eigen::Vector3f skin(0.85f, 0.62f, 0.48f), shirt(0.15f, 0.3f, 0.75f), trousers(0.55f, 0.2f, 0.15f),
		hair(0.3f, 0.2f, 0.1f);
	(void)hair;
	return {
		{ 0, { 0, 0, 0 }, { 150, 90, 100 }, trousers },               // pelvis
		{ 1, { 0, 230, 0 }, { 160, 230, 100 }, shirt },               // torso
		{ 2, { 0, 120, 0 }, { 85, 110, 95 }, skin },                  // head
		{ 3, { 0, 140, 0 }, { 45, 150, 45 }, shirt },                 // upper arm L
		{ 4, { 0, 140, 0 }, { 45, 150, 45 }, shirt },                 // upper arm R
		{ 5, { 0, 130, 0 }, { 38, 140, 38 }, skin },                  // forearm L
		{ 6, { 0, 130, 0 }, { 38, 140, 38 }, skin },                  // forearm R
		{ 7, { 0, 210, 0 }, { 70, 220, 70 }, trousers },              // thigh L
		{ 8, { 0, 210, 0 }, { 70, 220, 70 }, trousers },              // thigh R
		{ 9, { 0, 200, 0 }, { 55, 210, 55 }, { 0.9f, 0.9f, 0.85f } }, // shin L (socks)
		{ 10, { 0, 200, 0 }, { 55, 210, 55 }, { 0.9f, 0.9f, 0.85f } },
	};
}

// Blob shapes of the parts: a solid ellipsoid with semi-axes a has covariance
// diag(a²)/5. colourVar large = colours not learnt yet.
inline std::vector<BlobShape> makeShapes(const std::vector<Part> &parts, float colourVar = 1.f)
{
	std::vector<BlobShape> out;
	for (const Part &p : parts) {
		BlobShape s;
		s.bone = p.bone;
		for (int a = 0; a < 3; a++) {
			s.mean[a] = p.centre[a];
			s.colour[a] = p.colour[a];
		}
		s.cov[0] = p.semi.x() * p.semi.x() / 5.f;
		s.cov[3] = p.semi.y() * p.semi.y() / 5.f;
		s.cov[5] = p.semi.z() * p.semi.z() / 5.f;
		s.colourVar = colourVar;
		s.weight = p.semi.x() * p.semi.y() * p.semi.z();
		out.push_back(s);
	}
	return out;
}

struct PoseParams {
	float phase = 0.f; // jumping-jack phase, [0, 1)
	Eigen::Vector3f root{ 0.f, 950.f, 0.f };
	float yaw = 0.f; // radians about Y
};

inline Eigen::Matrix3f rotZ(float a) { return Eigen::AngleAxisf(a, Eigen::Vector3f::UnitZ()).toRotationMatrix(); }
inline Eigen::Matrix3f rotY(float a) { return Eigen::AngleAxisf(a, Eigen::Vector3f::UnitY()).toRotationMatrix(); }

// Bone frames of the jumping-jack body (bone Y axis along the limb).
inline void poseBones(const PoseParams &p, BoneFrame *bones)
{
	const float open = 0.5f - 0.5f * std::cos(2.f * float(M_PI) * p.phase);
	const float arm = 0.3f + 2.2f * open;
	const float leg = 0.06f + 0.25f * open;
	const Eigen::Matrix3f Ry = rotY(p.yaw);
	auto at = [&](const Eigen::Vector3f &local) -> Eigen::Vector3f {
		return p.root + Ry * local;
	};
	bones[0] = { Ry, p.root };
	bones[1] = { Ry, at({ 0, 100, 0 }) };
	bones[2] = { Ry, at({ 0, 600, 0 }) };
	for (int side = 0; side < 2; side++) {
		const float sgn = side == 0 ? 1.f : -1.f;
		// Rz(φ) maps the bone's +Y onto (sgn sin a, -cos a, 0).
		const float phiArm = std::atan2(-sgn * std::sin(arm), -std::cos(arm));
		const Eigen::Matrix3f Ra = Ry * rotZ(phiArm);
		const Eigen::Vector3f shoulder = at({ sgn * 205.f, 530.f, 0 });
		bones[3 + side] = { Ra, shoulder };
		bones[5 + side] = { Ra, shoulder + Ra * Eigen::Vector3f(0, 290.f, 0) };
		const float phiLeg = std::atan2(-sgn * std::sin(leg), -std::cos(leg));
		const Eigen::Matrix3f Rl = Ry * rotZ(phiLeg);
		const Eigen::Vector3f hip = at({ sgn * 90.f, -60.f, 0 });
		bones[7 + side] = { Rl, hip };
		bones[9 + side] = { Rl, hip + Rl * Eigen::Vector3f(0, 430.f, 0) };
	}
}

inline PoseParams motion(int frame)
{
	PoseParams p;
	p.phase = std::fmod(float(frame) / 30.f, 1.f);
	p.root = Eigen::Vector3f(300.f * std::sin(0.05f * frame), 950.f + 60.f * std::sin(2.f * float(M_PI) * p.phase),
				 200.f * std::cos(0.04f * frame));
	p.yaw = 0.02f * float(frame);
	return p;
}

inline common::Rig makeRig(int cameras, bool distortion = true)
{
	common::Rig rig;
	for (int c = 0; c < cameras; c++) {
		const double a = 2.0 * M_PI * c / cameras + 0.3;
		const Eigen::Vector3d eye(3400.0 * std::sin(a), 1700.0 + 150.0 * (c % 2), 3400.0 * std::cos(a));
		common::CameraCalibration cal = common::lookAtCamera("cam" + std::to_string(c), eye,
								     Eigen::Vector3d(0, 950, 0), 320, 240, 62.0);
		if (distortion)
			cal.distortion(0) = -0.08;
		rig.cameras.push_back(cal);
	}
	rig.volume.minMm = Eigen::Vector3d(-1400, 0, -1400);
	rig.volume.maxMm = Eigen::Vector3d(1400, 2200, 1400);
	return rig;
}

struct Rng {
	uint64_t s;
	explicit Rng(uint64_t seed) : s(seed * 2654435761u + 12345u) {}
	uint32_t next()
	{
		s ^= s << 13;
		s ^= s >> 7;
		s ^= s << 17;
		return uint32_t(s >> 11);
	}
	float uniform() { return (float(next() & 0xffffff) + 0.5f) / 16777216.f; }
	float gauss()
	{
		const float u = uniform(), v = uniform();
		return std::sqrt(-2.f * std::log(u)) * std::cos(2.f * float(M_PI) * v);
	}
};

struct RenderOptions {
	float noiseSigma = 0.f; // 8-bit levels
	float gain = 1.f;       // global illumination
	bool shadows = true;
	bool subject = true;
	uint64_t seed = 1;
};

// Per camera: RGB image, true mask (1 = body).
struct Frame {
	std::vector<std::vector<uint8_t>> rgb;
	std::vector<std::vector<uint8_t>> mask;
	std::vector<ImageView> views() const
	{
		std::vector<ImageView> v;
		for (size_t c = 0; c < rgb.size(); c++)
			v.push_back({ rgb[c].data(), 320, 240, 320 * 3 });
		return v;
	}
};

class Renderer
{
public:
	explicit Renderer(const common::Rig &rig) : rig_(rig), parts_(makeParts())
	{
		for (const common::CameraCalibration &cal : rig.cameras) {
			Cam cam;
			cam.w = cal.imageWidth;
			cam.h = cal.imageHeight;
			cam.eye = cal.centreWorld().cast<float>();
			cam.proj = cal.projector();
			cam.ray.reserve(size_t(cam.w) * size_t(cam.h));
			// Pixel rays (undistorted by fixed-point iteration, as
			// cv::undistortPoints); inline here so it is optimised with the
			// test even in Debug builds.
			const Eigen::Matrix3f Rt = cal.R.transpose().cast<float>();
			const common::Projector &pj = cam.proj;
			for (int v = 0; v < cam.h; v++)
				for (int u = 0; u < cam.w; u++) {
					const float yd = (float(v) - pj.cy) / pj.fy;
					const float xd = (float(u) - pj.cx - pj.skew * yd) / pj.fx;
					float x = xd, y = yd;
					for (int it = 0; it < 10; it++) {
						const float r2 = x * x + y * y;
						const float radial = 1.f + r2 * (pj.k1 + r2 * (pj.k2 + r2 * pj.k3));
						const float dx = 2.f * pj.p1 * x * y + pj.p2 * (r2 + 2.f * x * x);
						const float dy = pj.p1 * (r2 + 2.f * y * y) + 2.f * pj.p2 * x * y;
						x = (xd - dx) / radial;
						y = (yd - dy) / radial;
					}
					cam.ray.push_back((Rt * Eigen::Vector3f(x, y, 1.f)).normalized());
				}
			// Static background: floor checker + wall stripes.
			for (int i = 0; i < cam.w * cam.h; i++) {
				const Eigen::Vector3f &d = cam.ray[size_t(i)];
				Eigen::Vector3f col;
				if (d.y() < -1e-3f) {
					const float t = -cam.eye.y() / d.y();
					const Eigen::Vector3f q = cam.eye + t * d;
					const int cx = int(std::floor(q.x() / 400.f)),
						  cz = int(std::floor(q.z() / 400.f));
					const bool odd = ((cx + cz) & 1) != 0;
					col = odd ? Eigen::Vector3f(0.55f, 0.52f, 0.45f)
						  : Eigen::Vector3f(0.4f, 0.42f, 0.38f);
					cam.floor.push_back(q);
				} else {
					const float s =
						0.5f + 0.15f * std::sin(0.01f * std::atan2(d.x(), d.z()) * 1000.f);
					col = Eigen::Vector3f(0.6f * s + 0.2f, 0.65f * s + 0.2f, 0.7f * s + 0.15f);
					cam.floor.push_back(Eigen::Vector3f(NAN, NAN, NAN));
				}
				cam.bg.push_back(col);
			}
			cams_.push_back(std::move(cam));
		}
	}

	const std::vector<Part> &parts() const { return parts_; }

	void render(const BoneFrame *bones, const RenderOptions &o, Frame &out) const
	{
		Rng rng(o.seed);
		// World ellipsoids: centre, R (columns = axes), semi.
		struct E {
			Eigen::Vector3f c;
			Eigen::Matrix3f Rt;  // world -> ellipsoid axes
			Eigen::Vector3f inv; // 1/semi
			Eigen::Vector3f colour;
			float radius;
		};
		std::vector<E> es;
		for (const Part &p : parts_) {
			const BoneFrame &b = bones[p.bone];
			es.push_back({ b.rotation * p.centre + b.origin, b.rotation.transpose(), p.semi.cwiseInverse(),
				       p.colour, p.semi.maxCoeff() });
		}
		out.rgb.resize(cams_.size());
		out.mask.resize(cams_.size());
		for (size_t c = 0; c < cams_.size(); c++) {
			const Cam &cam = cams_[c];
			const int n = cam.w * cam.h;
			std::vector<uint8_t> &rgb = out.rgb[c];
			std::vector<uint8_t> &mask = out.mask[c];
			rgb.assign(size_t(n) * 3, 0);
			mask.assign(size_t(n), 0);
			std::vector<float> depth(size_t(n), INFINITY);
			std::vector<Eigen::Vector3f> col(cam.bg);
			if (o.subject) {
				for (const E &e : es) {
					// Screen box of the bounding sphere (generous for distortion).
					float u, v, z;
					if (!cam.proj.project(e.c.x(), e.c.y(), e.c.z(), u, v, &z))
						continue;
					const float r = 1.25f * e.radius * cam.proj.fx / z + 3.f;
					const int u0 = std::max(0, int(u - r)), u1 = std::min(cam.w - 1, int(u + r));
					const int v0 = std::max(0, int(v - r)), v1 = std::min(cam.h - 1, int(v + r));
					const Eigen::Vector3f o3 = (e.Rt * (cam.eye - e.c)).cwiseProduct(e.inv);
					for (int y = v0; y <= v1; y++)
						for (int x = u0; x <= u1; x++) {
							const int i = y * cam.w + x;
							const Eigen::Vector3f d3 =
								(e.Rt * cam.ray[size_t(i)]).cwiseProduct(e.inv);
							float t;
							if (!hit(o3, d3, t) || t >= depth[size_t(i)])
								continue;
							depth[size_t(i)] = t;
							const Eigen::Vector3f nrm = (o3 + t * d3).normalized();
							const float shade =
								0.8f + 0.2f * std::fabs(nrm.dot(d3.normalized()));
							col[size_t(i)] = e.colour * shade;
							mask[size_t(i)] = 1;
						}
				}
				if (o.shadows) {
					for (int i = 0; i < n; i++) {
						if (mask[size_t(i)] || std::isnan(cam.floor[size_t(i)].x()))
							continue;
						const Eigen::Vector3f &q = cam.floor[size_t(i)];
						// Light from above, slightly soft: darken by the
						// body's vertical cover at q.
						float shadow = 0.f;
						for (const E &e : es) {
							const Eigen::Vector3f o3 =
								(e.Rt * (q - e.c)).cwiseProduct(e.inv);
							const Eigen::Vector3f d3 =
								(e.Rt * Eigen::Vector3f(0, 1, 0)).cwiseProduct(e.inv);
							float t;
							if (hit(o3, d3, t)) {
								shadow = 1.f;
								break;
							}
						}
						col[size_t(i)] *= 1.f - 0.35f * shadow;
					}
				}
			}
			for (int i = 0; i < n; i++)
				for (int k = 0; k < 3; k++) {
					const float val =
						255.f * o.gain * col[size_t(i)][k] + o.noiseSigma * rng.gauss();
					rgb[size_t(i) * 3 + size_t(k)] = uint8_t(std::clamp(val + 0.5f, 0.f, 255.f));
				}
		}
	}

	// True occupancy of finest cell centres of a voxel grid (the body volume).
	std::vector<uint8_t> trueOccupancy(const BoneFrame *bones, const float origin[3], float finest, int nx, int ny,
					   int nz) const
	{
		std::vector<uint8_t> occ(size_t(nx) * ny * nz, 0);
		for (const Part &p : parts_) {
			const BoneFrame &b = bones[p.bone];
			const Eigen::Vector3f c = b.rotation * p.centre + b.origin;
			const float r = p.semi.maxCoeff();
			const int i0 = std::max(0, int((c.x() - r - origin[0]) / finest)),
				  i1 = std::min(nx - 1, int((c.x() + r - origin[0]) / finest));
			const int j0 = std::max(0, int((c.y() - r - origin[1]) / finest)),
				  j1 = std::min(ny - 1, int((c.y() + r - origin[1]) / finest));
			const int k0 = std::max(0, int((c.z() - r - origin[2]) / finest)),
				  k1 = std::min(nz - 1, int((c.z() + r - origin[2]) / finest));
			for (int k = k0; k <= k1; k++)
				for (int j = j0; j <= j1; j++)
					for (int i = i0; i <= i1; i++) {
						const Eigen::Vector3f q(origin[0] + finest * (i + 0.5f),
									origin[1] + finest * (j + 0.5f),
									origin[2] + finest * (k + 0.5f));
						const Eigen::Vector3f l =
							(b.rotation.transpose() * (q - b.origin) - p.centre)
								.cwiseQuotient(p.semi);
						if (l.squaredNorm() <= 1.f)
							occ[(size_t(k) * ny + j) * nx + i] = 1;
					}
		}
		return occ;
	}

private:
	struct Cam {
		int w = 0, h = 0;
		Eigen::Vector3f eye;
		common::Projector proj;
		std::vector<Eigen::Vector3f> ray, bg, floor;
	};

	static bool hit(const Eigen::Vector3f &o, const Eigen::Vector3f &d, float &t)
	{
		const float a = d.squaredNorm(), b = o.dot(d), c = o.squaredNorm() - 1.f;
		const float disc = b * b - a * c;
		if (disc < 0.f)
			return false;
		const float s = std::sqrt(disc);
		t = (-b - s) / a;
		if (t < 0.f)
			t = (-b + s) / a;
		return t >= 0.f;
	}

	const common::Rig &rig_;
	std::vector<Part> parts_;
	std::vector<Cam> cams_;
};

// Rasterises a voxel set onto the finest grid (for IoU against the truth).
inline std::vector<uint8_t> rasterise(const VoxelSet &set, int nx, int ny, int nz)
{
	std::vector<uint8_t> occ(size_t(nx) * ny * nz, 0);
	for (int n = 0; n < set.count; n++) {
		const Voxel &v = set.voxels[size_t(n)];
		for (int k = v.iz; k < std::min(nz, v.iz + v.size); k++)
			for (int j = v.iy; j < std::min(ny, v.iy + v.size); j++)
				for (int i = v.ix; i < std::min(nx, v.ix + v.size); i++)
					occ[(size_t(k) * ny + j) * nx + i] = 1;
	}
	return occ;
}

inline double iou(const std::vector<uint8_t> &a, const std::vector<uint8_t> &b)
{
	size_t inter = 0, uni = 0;
	for (size_t i = 0; i < a.size(); i++) {
		inter += a[i] && b[i];
		uni += a[i] || b[i];
	}
	return uni ? double(inter) / double(uni) : 1.0;
}

} // namespace pirouette::evidence::testing
