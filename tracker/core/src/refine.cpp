// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/refine.h"

#include <algorithm>
#include <cmath>

#include "pirouette/core/particle_filter.h"

namespace pirouette::core {

Status LocalRefiner::init(const LatentModel &model, const RefineConfig &config)
{
	initialised_ = false;
	if (Status s = validate(model); !s)
		return s;
	q_ = model.gp.latentDim;
	joints_ = model.layout.thetaCount;
	int outputs[kMaxJointAngles];
	for (int j = 0; j < joints_; ++j)
		outputs[j] = model.layout.thetaOffset + j;
	if (Status s = gp_.init(model.gp, outputs, joints_); !s)
		return s;
	if (!(config.latentScale > 0.f) || !(config.posScaleMm > 0.f) || !(config.yawScaleRad > 0.f) ||
	    !(config.stepScale > 0.f) || !(config.diffScale > 0.f) || config.iterations < 0 || config.backtracks < 0 ||
	    config.particles < 0)
		return Status::error(-EINVAL, "refiner: scales must be > 0, counts >= 0");
	// Latent scale per dimension: the spread of the pseudo-inputs (where the
	// GP mean has support), times latentScale.
	const int m = model.gp.pseudoCount;
	for (int c = 0; c < q_; ++c) {
		double s = 0, s2 = 0;
		for (int j = 0; j < m; ++j) {
			const double v = model.gp.pseudoInputs[size_t(j) * q_ + c];
			s += v;
			s2 += v * v;
		}
		const double mean = s / m;
		const double sd = std::sqrt(std::max(1e-12, s2 / m - mean * mean));
		latentSd_[c] = float(sd);
	}
	initialised_ = true;
	setConfig(config);
	return Status::ok();
}

void LocalRefiner::setConfig(const RefineConfig &c)
{
	config_ = c;
	config_.particles = std::clamp(c.particles, 0, kMaxRefined);
	for (int k = 0; k < q_; ++k)
		scale_[k] = latentSd_[k] * config_.latentScale;
	scale_[q_ + 0] = scale_[q_ + 1] = scale_[q_ + 2] = config_.posScaleMm;
	scale_[q_ + 3] = config_.yawScaleRad;
}

void LocalRefiner::apply(const RefineParticle &p, const float *u, Pose &out) const
{
	float x[kMaxLatentDim];
	for (int c = 0; c < q_; ++c)
		x[c] = p.x[c] + u[c] * scale_[c];
	out.jointAngleCount = joints_;
	gp_.evaluate(x, out.jointAngles);
	for (int c = 0; c < 3; ++c)
		out.rootPos[c] = p.pos[c] + u[q_ + c] * scale_[q_ + c];
	const float yaw = u[q_ + 3] * scale_[q_ + 3];
	const float qy[4] = { std::cos(0.5f * yaw), 0.f, std::sin(0.5f * yaw), 0.f };
	detail::quatMul(qy, p.quat, out.rootQuat);
	detail::quatNormalise(out.rootQuat);
}

float LocalRefiner::evaluate(Scorer &scorer, const RefineParticle &p, const float *u, bool &ok)
{
	apply(p, u, pose_);
	PoseBatch b;
	b.count = 1;
	b.jointAngleCount = pose_.jointAngleCount;
	b.jointAngles = pose_.jointAngles;
	b.rootQuat = pose_.rootQuat;
	b.rootPos = pose_.rootPos;
	float d = INFINITY;
	if (!scorer.score(b, &d) || !std::isfinite(d)) {
		ok = false;
		return INFINITY;
	}
	return std::log(std::max(d, 0.f) + config_.eps);
}

bool LocalRefiner::gradient(Scorer &scorer, const RefineParticle &p, float *grad)
{
	if (!initialised_)
		return false;
	const int n = q_ + 4;
	float u[kMaxParams] = {};
	bool ok = true;
	const float f0 = evaluate(scorer, p, u, ok);
	const float h = config_.diffScale;
	for (int k = 0; k < n && ok; ++k) {
		u[k] = h;
		const float f1 = evaluate(scorer, p, u, ok);
		u[k] = 0.f;
		grad[k] = (f1 - f0) / (h * scale_[k]);
	}
	return ok;
}

int LocalRefiner::refine(Scorer &scorer, RefineParticle &p)
{
	if (!enabled())
		return 0;
	const int n = q_ + 4;
	float u[kMaxParams] = {}, trial[kMaxParams], g[kMaxParams];
	bool ok = true;
	int calls = 0;
	float f0 = std::log(std::max(p.divergence, 0.f) + config_.eps);
	if (!std::isfinite(f0))
		return 0;
	const float h = config_.diffScale;
	for (int it = 0; it < config_.iterations; ++it) {
		double norm2 = 0.0;
		for (int k = 0; k < n; ++k) {
			std::copy_n(u, n, trial);
			trial[k] += h;
			const float f1 = evaluate(scorer, p, trial, ok);
			calls++;
			if (!ok)
				return 0;
			g[k] = (f1 - f0) / h;
			norm2 += double(g[k]) * g[k];
		}
		if (!(norm2 > 0.0))
			break;
		const float inv = float(1.0 / std::sqrt(norm2));
		float step = config_.stepScale;
		bool accepted = false;
		for (int b = 0; b <= config_.backtracks; ++b, step *= 0.5f) {
			for (int k = 0; k < n; ++k)
				trial[k] = u[k] - step * g[k] * inv;
			const float f1 = evaluate(scorer, p, trial, ok);
			calls++;
			if (!ok)
				return 0;
			if (f1 < f0) {
				std::copy_n(trial, n, u);
				f0 = f1;
				accepted = true;
				break;
			}
		}
		if (!accepted)
			break;
	}
	// Write the refined point back (x, root, joints = GP mean at the new x).
	apply(p, u, pose_);
	for (int c = 0; c < q_; ++c)
		p.x[c] += u[c] * scale_[c];
	std::copy_n(pose_.jointAngles, joints_, p.joints);
	std::copy_n(pose_.rootPos, 3, p.pos);
	std::copy_n(pose_.rootQuat, 4, p.quat);
	p.divergence = std::max(0.f, std::exp(f0) - config_.eps);
	return calls;
}

int LocalRefiner::selectBest(const float *d, int n, int count, int *out)
{
	count = std::clamp(count, 0, kMaxRefined);
	if (count == 0)
		return 0;
	int have = 0;
	for (int i = 0; i < n; ++i) {
		if (!std::isfinite(d[i]))
			continue;
		if (have == count && !(d[i] < d[out[have - 1]]))
			continue;
		int j = have < count ? have++ : have - 1;
		while (j > 0 && d[out[j - 1]] > d[i]) {
			out[j] = out[j - 1];
			--j;
		}
		out[j] = i;
	}
	return have;
}

} // namespace pirouette::core
