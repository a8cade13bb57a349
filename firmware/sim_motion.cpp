// SPDX-License-Identifier: Apache-2.0
#include "sim_motion.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "pirouette/mocap/mocap.h"

namespace pirouette::firmware {

namespace {

bool hasExt(const std::string &p, const char *ext)
{
	std::string e = std::filesystem::path(p).extension().string();
	std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
	return e == ext;
}

} // namespace

sim::Skeleton skeletonFromFk(const body::BodyModel &m, const body::FkResult<double> &fk)
{
	using namespace body;
	sim::Skeleton s;
	auto put = [&](sim::Joint j, const Eigen::Vector3d &v) {
		for (int k = 0; k < 3; ++k)
			s.p[j][k] = static_cast<float>(v[k]);
	};
	auto O = [&](Segment g) {
		return Eigen::Vector3d(fk.bones[g].origin);
	};
	auto tip = [&](Segment g) {
		return Eigen::Vector3d(fk.bones[g].rotation * m.tip[g] + fk.bones[g].origin);
	};
	put(sim::kPelvis, O(Pelvis));
	put(sim::kThorax, 0.5 * (O(LUpperArm) + O(RUpperArm)));
	put(sim::kNeck, O(Head));
	put(sim::kHeadTop, tip(Head));
	put(sim::kLShoulder, O(LUpperArm));
	put(sim::kLElbow, O(LForearm));
	put(sim::kLWrist, O(LHand));
	put(sim::kLHand, tip(LHand));
	put(sim::kRShoulder, O(RUpperArm));
	put(sim::kRElbow, O(RForearm));
	put(sim::kRWrist, O(RHand));
	put(sim::kRHand, tip(RHand));
	put(sim::kLHip, O(LThigh));
	put(sim::kLKnee, O(LShin));
	put(sim::kLAnkle, O(LFoot));
	put(sim::kLToe, tip(LFoot));
	put(sim::kRHip, O(RThigh));
	put(sim::kRKnee, O(RShin));
	put(sim::kRAnkle, O(RFoot));
	put(sim::kRToe, tip(RFoot));
	return s;
}

size_t SimMotion::index(uint64_t slot) const
{
	const uint64_t i = slot >= background ? slot - background : 0;
	return static_cast<size_t>(std::min<uint64_t>(i, frames ? frames - 1 : 0));
}

sim::Skeleton SimMotion::skeleton(uint64_t slot, std::array<Eigen::Vector3d, body::kNumEvalJoints> *joints) const
{
	if (synthetic) {
		const sim::Skeleton s = sim::syntheticWalker(static_cast<double>(index(slot) + start) / rate);
		if (joints) {
			static const sim::Joint kMap[body::kNumEvalJoints] = {
				sim::kPelvis, sim::kNeck,   sim::kHeadTop, sim::kLShoulder, sim::kRShoulder,
				sim::kLElbow, sim::kRElbow, sim::kLWrist,  sim::kRWrist,    sim::kLHip,
				sim::kRHip,   sim::kLKnee,  sim::kRKnee,   sim::kLAnkle,    sim::kRAnkle,
			};
			for (int j = 0; j < body::kNumEvalJoints; ++j)
				(*joints)[static_cast<size_t>(j)] =
					Eigen::Vector3d(s.p[kMap[j]][0], s.p[kMap[j]][1], s.p[kMap[j]][2]);
		}
		return s;
	}
	body::FkResult<double> fk;
	body::forwardKinematics(model, poses[index(slot)], fk);
	if (joints)
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			(*joints)[static_cast<size_t>(j)] = fk.joints[static_cast<size_t>(j)];
	return skeletonFromFk(model, fk);
}

void SimMotion::sceneAt(uint64_t slot, int64_t, bool bg, sim::Scene &scene)
{
	if (bg)
		return;
	sim::Skeleton s = skeleton(slot, nullptr);
	sim::buildBody(s, shape, scene);
}

void loadMotion(const std::vector<std::string> &clip, const MotionOptions &opts, SimMotion &out, std::string *note)
{
	out.rate = opts.rateHz;
	out.background = opts.background;
	out.shape = opts.shape;
	if (clip.empty() || clip[0].empty())
		throw std::runtime_error("no clip: expected a .bvh file, or a .asf and a .amc file, or `synthetic`");
	out.clipName = clip[0];
	if (clip[0] == "synthetic") {
		out.synthetic = true;
		if (opts.place)
			throw std::runtime_error(
				"synthetic: the walker has its own path (placement needs a mocap clip)");
		out.start = opts.start;
		out.frames = opts.frames > 0 ? opts.frames : static_cast<uint64_t>(10 * opts.rateHz);
	} else {
		mocap::LoadOptions opt;
		opt.bvhUnitMm = opts.bvhUnitMm;
		mocap::Clip mc;
		if (clip.size() >= 2 && (hasExt(clip[0], ".asf") || hasExt(clip[1], ".asf"))) {
			const std::string asf = hasExt(clip[0], ".asf") ? clip[0] : clip[1];
			const std::string amc = hasExt(clip[0], ".asf") ? clip[1] : clip[0];
			mc = mocap::loadAsfAmc(asf, amc, opt);
			out.clipName = asf + " " + amc;
		} else if (hasExt(clip[0], ".bvh")) {
			mc = mocap::loadBvh(clip[0], opt);
		} else {
			throw std::runtime_error(clip[0] +
						 ": expected a .bvh file, or a .asf and a .amc file, or `synthetic`");
		}
		const mocap::Retargeted rt = mocap::retarget(mc);
		out.model = rt.model;
		out.poses = mocap::resample(rt.poses, rt.fps, opts.rateHz);
		if (out.poses.empty())
			throw std::runtime_error(out.clipName + ": no frames after resampling to the rig rate");
		// Bone-length mismatch goes into the model, so the ground truth is the
		// rendered subject's; girth stays a renderer-only change.
		if (out.shape.limbLength != 1.f) {
			const double k = out.shape.limbLength;
			for (auto &o : out.model.offset)
				o *= k;
			for (auto &t : out.model.tip)
				t *= k;
			for (auto &j : out.model.jointOffset)
				j *= k;
			for (auto &p : out.poses)
				p.rootPos.y() *= k;
			out.shape.limbLength = 1.f;
		}
		if (opts.center) {
			Eigen::Vector3d mean = Eigen::Vector3d::Zero();
			for (const auto &p : out.poses)
				mean += p.rootPos;
			mean /= static_cast<double>(out.poses.size());
			for (auto &p : out.poses) {
				p.rootPos.x() -= mean.x();
				p.rootPos.z() -= mean.z();
			}
		}
		if (opts.ground) {
			// Some sources put the floor elsewhere (e.g. the MotionBuilder BVH of
			// CMU 16_15 stands ~1 m up): put the lowest ankle of the clip at
			// kGroundAnkleMm.
			double minY = 1e18;
			for (const auto &p : out.poses) {
				body::FkResult<double> fk;
				body::forwardKinematics(out.model, p, fk);
				minY = std::min({ minY, fk.joints[body::JLAnkle].y(), fk.joints[body::JRAnkle].y() });
			}
			const double shift = kGroundAnkleMm - minY;
			for (auto &p : out.poses)
				p.rootPos.y() += shift;
			if (std::abs(shift) > 50.0 && note) {
				char b[64];
				snprintf(b, sizeof(b), "%+.0f mm", shift);
				*note = out.clipName + ": moved the clip " + b + " in Y to put its feet on the floor";
			}
		}
		if (opts.start >= out.poses.size()) {
			char b[160];
			snprintf(b, sizeof(b),
				 ": --start frame %llu is past the clip's last frame (%zu frames at %.0f Hz)",
				 static_cast<unsigned long long>(opts.start), out.poses.size(), opts.rateHz);
			throw std::runtime_error(out.clipName + b);
		}
		out.poses.erase(out.poses.begin(), out.poses.begin() + static_cast<long>(opts.start));
		out.frames = out.poses.size();
		if (opts.frames > 0)
			out.frames = std::min<uint64_t>(out.frames, opts.frames);
		out.poses.resize(out.frames);
		if (opts.place) {
			Eigen::Vector3d mean = Eigen::Vector3d::Zero();
			for (const auto &p : out.poses)
				mean += p.rootPos;
			mean /= static_cast<double>(out.poses.size());
			const Eigen::AngleAxisd yaw(opts.placeYawRad, Eigen::Vector3d::UnitY());
			for (auto &p : out.poses) {
				Eigen::Vector3d d = p.rootPos - mean;
				d.y() = 0;
				d = yaw * d;
				p.rootPos =
					Eigen::Vector3d(opts.placeXMm + d.x(), p.rootPos.y(), opts.placeZMm + d.z());
				p.root = Eigen::Quaterniond(yaw) * p.root;
				p.root.normalize();
			}
		}
	}
}

void placementFromSeed(uint64_t seed, double radiusMm, MotionOptions &opts)
{
	// splitmix64: three independent uniforms from the seed.
	uint64_t z = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
	auto next = [&z]() {
		z += 0x9E3779B97F4A7C15ull;
		uint64_t x = z;
		x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
		x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
		x ^= x >> 31;
		return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
	};
	const double r = radiusMm * std::sqrt(next()), a = 2.0 * M_PI * next();
	opts.place = true;
	opts.placeXMm = r * std::cos(a);
	opts.placeZMm = r * std::sin(a);
	opts.placeYawRad = 2.0 * M_PI * next() - M_PI;
}

} // namespace pirouette::firmware
