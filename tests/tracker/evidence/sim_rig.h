// SPDX-License-Identifier: Apache-2.0
#pragma once

// Frames for the evidence tests and benchmark from the simulated rig of
// hal/sim (the renderer behind `pirouette sim render`), driven in-process by a
// real CMU clip excerpt (tests/data/mocap: subject 05, dance 05_02) retargeted
// onto the body model the way `pirouette sim render` does it. Nothing is
// written to disk. With every frame come the renderer's true masks, the true
// body volume (finest voxel cells whose centre is inside a subject primitive)
// and the true centroid of every body part, plus the true bone frames (for
// candidates and for blob truth).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pirouette/body/body_model.h"
#include "pirouette/common/rig.h"
#include "pirouette/evidence/appearance.h"
#include "pirouette/evidence/silhouette.h"
#include "pirouette/evidence/voxels.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/sim/figure.h"
#include "pirouette/sim/world.h"

#include "sim_motion.h"

namespace pirouette::evidence::testing {

inline constexpr int kSimBones = body::kNumSegments;

// Body part of the renderer -> the body-model segment (= blob) it moves with.
inline constexpr body::Segment kPartSegment[sim::kPartCount] = {
	body::Head,   // head (and hair)
	body::Head,   // neck
	body::Torso,  // torso
	body::Pelvis, // hips
	body::Torso,  // shoulders
	body::LUpperArm, body::RUpperArm, body::LForearm, body::RForearm, body::LHand, body::RHand,
	body::LThigh,    body::RThigh,    body::LShin,    body::RShin,    body::LFoot, body::RFoot,
};

// The body-model bone frames -> the renderer's joints: the one `pirouette sim
// render` uses (firmware/sim_motion.h).
using firmware::skeletonFromFk;

// The clip on the body model at the rig rate, centred in XZ, feet on the
// floor: loaded by `pirouette sim render`'s own firmware::loadMotion.
struct SimMotion {
	body::BodyModel model;
	std::vector<body::Pose<double>> poses;

	explicit SimMotion(double fps)
	{
		const std::string dir = PIROUETTE_TEST_DATA_DIR "/mocap/";
		firmware::MotionOptions mo;
		mo.rateHz = fps;
		firmware::SimMotion m;
		firmware::loadMotion({ dir + "05.asf", dir + "05_02_200.amc" }, mo, m);
		model = m.model;
		poses = m.poses;
	}
	sim::Skeleton skeleton(const body::Pose<double> &p) const
	{
		body::FkResult<double> fk;
		body::forwardKinematics(model, p, fk);
		return skeletonFromFk(model, fk);
	}
	void bones(int frame, BoneFrame *out) const
	{
		body::FkResult<double> fk;
		body::forwardKinematics(model, poses[size_t(std::clamp(frame, 0, int(poses.size()) - 1))], fk);
		for (int b = 0; b < kSimBones; b++) {
			out[b].rotation = fk.bones[size_t(b)].rotation.cast<float>();
			out[b].origin = fk.bones[size_t(b)].origin.cast<float>();
		}
	}
	void scene(int frame, sim::Scene &s) const
	{
		sim::Skeleton sk = skeleton(poses[size_t(std::clamp(frame, 0, int(poses.size()) - 1))]);
		sim::buildBody(sk, sim::BodyShape{}, s);
	}
};

inline bool insidePrimitive(const sim::Primitive &p, const Eigen::Vector3f &q)
{
	const Eigen::Vector3f a(p.a[0], p.a[1], p.a[2]);
	if (p.kind == sim::Primitive::Kind::Capsule) {
		const Eigen::Vector3f ab = Eigen::Vector3f(p.b[0], p.b[1], p.b[2]) - a;
		const float t = std::clamp((q - a).dot(ab) / std::max(ab.squaredNorm(), 1e-6f), 0.f, 1.f);
		return (q - a - t * ab).squaredNorm() <= p.radii[0] * p.radii[0];
	}
	float s = 0.f;
	for (int r = 0; r < 3; r++) {
		const float d =
			(q - a).dot(Eigen::Vector3f(p.axes[3 * r], p.axes[3 * r + 1], p.axes[3 * r + 2])) / p.radii[r];
		s += d * d;
	}
	return s <= 1.f;
}

// The true body volume on a voxel grid (finest cells, x fastest) and the
// centroid and volume of each segment's part of it.
struct TrueVolume {
	int nx = 0, ny = 0, nz = 0;
	std::vector<uint8_t> occupied;
	std::array<Eigen::Vector3f, kSimBones> centroid{};
	std::array<Eigen::Matrix3f, kSimBones> cov{};
	std::array<float, kSimBones> cells{};
	std::array<Eigen::Vector3f, kSimBones> colour{};
};

inline void trueVolume(const sim::Scene &scene, const float origin[3], float finest, int nx, int ny, int nz,
		       TrueVolume &out)
{
	out.nx = nx;
	out.ny = ny;
	out.nz = nz;
	out.occupied.assign(size_t(nx) * size_t(ny) * size_t(nz), 0);
	std::array<Eigen::Vector3d, kSimBones> s1{}, col{};
	std::array<Eigen::Matrix3d, kSimBones> s2{};
	std::array<double, kSimBones> n{};
	for (int b = 0; b < kSimBones; b++) {
		s1[size_t(b)].setZero();
		col[size_t(b)].setZero();
		s2[size_t(b)].setZero();
	}
	for (int pi = 0; pi < scene.count; pi++) {
		const sim::Primitive &p = scene.prims[pi];
		if (!p.subject)
			continue;
		float lo[3], hi[3];
		const float r = std::max({ p.radii[0], p.kind == sim::Primitive::Kind::Capsule ? 0.f : p.radii[1],
					   p.kind == sim::Primitive::Kind::Capsule ? 0.f : p.radii[2] });
		for (int a = 0; a < 3; a++) {
			const float e = p.kind == sim::Primitive::Kind::Capsule ? p.b[a] : p.a[a];
			lo[a] = std::min(p.a[a], e) - r;
			hi[a] = std::max(p.a[a], e) + r;
		}
		const int n3[3] = { nx, ny, nz };
		int i0[3], i1[3];
		for (int a = 0; a < 3; a++) {
			i0[a] = std::max(0, int(std::floor((lo[a] - origin[a]) / finest)));
			i1[a] = std::min(n3[a] - 1, int(std::floor((hi[a] - origin[a]) / finest)));
		}
		const size_t seg = size_t(kPartSegment[p.part]);
		for (int k = i0[2]; k <= i1[2]; k++)
			for (int j = i0[1]; j <= i1[1]; j++)
				for (int i = i0[0]; i <= i1[0]; i++) {
					const Eigen::Vector3f q(origin[0] + finest * (float(i) + 0.5f),
								origin[1] + finest * (float(j) + 0.5f),
								origin[2] + finest * (float(k) + 0.5f));
					uint8_t &o = out.occupied[(size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) +
								  size_t(i)];
					if (o || !insidePrimitive(p, q))
						continue; // first primitive wins where parts overlap
					o = 1;
					const Eigen::Vector3d qd = q.cast<double>();
					s1[seg] += qd;
					s2[seg] += qd * qd.transpose();
					col[seg] += Eigen::Vector3d(p.rgb[0], p.rgb[1], p.rgb[2]) / 255.0;
					n[seg] += 1;
				}
	}
	for (size_t b = 0; b < size_t(kSimBones); b++) {
		out.cells[b] = float(n[b]);
		if (n[b] == 0) {
			out.centroid[b].setZero();
			out.cov[b].setIdentity();
			out.colour[b].setConstant(0.5f);
			continue;
		}
		const Eigen::Vector3d m = s1[b] / n[b];
		out.centroid[b] = m.cast<float>();
		out.cov[b] = (s2[b] / n[b] - m * m.transpose()).cast<float>() +
			     (finest * finest / 12.f) * Eigen::Matrix3f::Identity();
		out.colour[b] = (col[b] / n[b]).cast<float>();
	}
}

// Per-subject blob shapes, one per segment: the moments of the segment's true
// volume at motion frame `frame`, in the bone's frame (what learning the
// subject's blobs would give). colourVar large = colours not learnt yet.
inline std::vector<BlobShape> subjectShapes(const SimMotion &motion, const float origin[3], float finest, int nx,
					    int ny, int nz, int frame, float colourVar)
{
	sim::Scene scene;
	motion.scene(frame, scene);
	TrueVolume tv;
	trueVolume(scene, origin, finest, nx, ny, nz, tv);
	BoneFrame bones[kSimBones];
	motion.bones(frame, bones);
	float total = 0.f;
	for (float c : tv.cells)
		total += c;
	std::vector<BlobShape> out;
	for (int b = 0; b < kSimBones; b++) {
		const size_t s = size_t(b);
		if (tv.cells[s] <= 0.f)
			continue;
		const Eigen::Matrix3f &R = bones[b].rotation;
		const Eigen::Vector3f m = R.transpose() * (tv.centroid[s] - bones[b].origin);
		const Eigen::Matrix3f c = R.transpose() * tv.cov[s] * R;
		BlobShape sh;
		sh.bone = b;
		for (int a = 0; a < 3; a++) {
			sh.mean[a] = m[a];
			sh.colour[a] = tv.colour[s][a];
		}
		sh.cov[0] = c(0, 0);
		sh.cov[1] = c(0, 1);
		sh.cov[2] = c(0, 2);
		sh.cov[3] = c(1, 1);
		sh.cov[4] = c(1, 2);
		sh.cov[5] = c(2, 2);
		sh.colourVar = colourVar;
		sh.weight = tv.cells[s] / total;
		out.push_back(sh);
	}
	return out;
}

struct SimOptions {
	const char *rig = PIROUETTE_SOURCE_DIR "/config/rigs/sim5.yaml";
	double noiseSigma = 2.0;
	bool shadows = true;
	double drift = 0.0;  // illumination drift amplitude (gain 1 ± drift)
	int deadCamera = -1; // camera dead from the first motion frame on
	int failCamera = -1; // camera with an exposure jump x3 from the first motion frame on
	int backgroundFrames = 20;
	int firstFrame = 1; // motion frame of the first subject slot
	int stride = 1;     // motion frames per slot (more motion in fewer slots)
	uint64_t seed = 1;
};

// One slot of the simulated rig.
struct SimFrame {
	bool background = true;
	int motionFrame = -1; // clip frame at the rig rate (subject slots)
	std::array<ImageView, kMaxCameras> views{};
	std::array<std::vector<uint8_t>, kMaxCameras> rgb, trueMask; // trueMask: 1 = subject
};

// The rig, streaming: next() renders the next trigger slot.
class SimRig : public sim::SceneSource
{
public:
	explicit SimRig(const SimOptions &o) : options_(o)
	{
		std::string err;
		if (!common::loadRig(o.rig, rig_, &err))
			fail(err.c_str());
		motion_ = new SimMotion(rig_.frameRateHz);
		sim::SimConfig cfg;
		cfg.seed = o.seed;
		cfg.noiseSigma = o.noiseSigma;
		cfg.shadows = o.shadows;
		cfg.illuminationDrift = o.drift;
		cfg.backgroundFrames = o.backgroundFrames;
		cfg.cameras.resize(size_t(rig_.cameraCount()));
		if (o.deadCamera >= 0)
			cfg.cameras[size_t(o.deadCamera)].dead.from = o.backgroundFrames;
		if (o.failCamera >= 0)
			cfg.cameras[size_t(o.failCamera)].exposureJumps.push_back(
				{ uint64_t(o.backgroundFrames), 3.0 });
		if (!world_.init(rig_, cfg, this))
			fail("sim world init");
		world_.setRenderMasks(true);
		for (int c = 0; c < world_.cameraCount(); c++) {
			hal::CameraConfig cc;
			cc.width = uint32_t(rig_.cameras[size_t(c)].imageWidth);
			cc.height = uint32_t(rig_.cameras[size_t(c)].imageHeight);
			if (!world_.camera(c).configure(cc) || !world_.camera(c).start())
				fail("sim camera start");
		}
		if (!world_.trigger().configure(hal::TriggerConfig{}) || !world_.trigger().start())
			fail("sim trigger start");
		world_.clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
	}
	~SimRig() override { delete motion_; }
	SimRig(const SimRig &) = delete;
	SimRig &operator=(const SimRig &) = delete;

	const common::Rig &rig() const { return rig_; }
	const SimMotion &motion() const { return *motion_; }
	int motionFrames() const { return int(motion_->poses.size()); }

	// Renders the next slot into f (views of dropped / dead cameras: data nullptr).
	void next(SimFrame &f)
	{
		hal::TriggerEdge edge;
		if (!world_.trigger().waitEdge(edge, 1'000'000'000))
			fail("sim: no trigger edge");
		f.background = edge.seq < uint64_t(options_.backgroundFrames);
		f.motionFrame = f.background ? -1 : frameOf(edge.seq);
		for (int c = 0; c < world_.cameraCount(); c++) {
			hal::FrameBuffer fb;
			ImageView &v = f.views[size_t(c)];
			v = ImageView{};
			if (!world_.camera(c).dequeue(fb, 30'000'000) || fb.triggerSeq != edge.seq) {
				if (fb.data)
					if (!world_.camera(c).release(fb))
						fail("sim: release failed");
				continue;
			}
			const size_t bytes = size_t(fb.stride) * fb.height;
			f.rgb[size_t(c)].assign(fb.data, fb.data + bytes);
			const uint8_t *m = world_.camera(c).maskOf(fb);
			f.trueMask[size_t(c)].assign(size_t(fb.width) * fb.height, 0);
			for (size_t i = 0; m && i < f.trueMask[size_t(c)].size(); i++)
				f.trueMask[size_t(c)][i] = m[i] != 0;
			v.data = f.rgb[size_t(c)].data();
			v.width = int(fb.width);
			v.height = int(fb.height);
			v.stride = int(fb.stride);
			if (!world_.camera(c).release(fb))
				fail("sim: release failed");
		}
	}

	void sceneAt(uint64_t slot, int64_t, bool background, sim::Scene &scene) override
	{
		if (!background)
			motion_->scene(frameOf(slot), scene);
	}

private:
	[[noreturn]] static void fail(const char *what)
	{
		std::fprintf(stderr, "sim_rig.h: %s\n", what);
		std::abort();
	}
	int frameOf(uint64_t slot) const
	{
		const int i = options_.firstFrame + int(slot - uint64_t(options_.backgroundFrames)) * options_.stride;
		return std::min(i, int(motion_->poses.size()) - 1);
	}

	SimOptions options_;
	common::Rig rig_;
	SimMotion *motion_ = nullptr;
	sim::SimWorld world_;
};

// Rasterises a voxel set onto the finest grid (for IoU against the truth).
inline std::vector<uint8_t> rasterise(const VoxelSet &set, int nx, int ny, int nz)
{
	std::vector<uint8_t> occ(size_t(nx) * size_t(ny) * size_t(nz), 0);
	for (int n = 0; n < set.count; n++) {
		const Voxel &v = set.voxels[size_t(n)];
		for (int k = v.iz; k < std::min(nz, v.iz + v.size); k++)
			for (int j = v.iy; j < std::min(ny, v.iy + v.size); j++)
				for (int i = v.ix; i < std::min(nx, v.ix + v.size); i++)
					occ[(size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i)] = 1;
	}
	return occ;
}

inline double iou(const uint8_t *a, const uint8_t *b, size_t n)
{
	size_t inter = 0, uni = 0;
	for (size_t i = 0; i < n; i++) {
		inter += a[i] && b[i];
		uni += a[i] || b[i];
	}
	return uni ? double(inter) / double(uni) : 1.0;
}

} // namespace pirouette::evidence::testing
