// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/baselines.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "pirouette/body/body_model.h"
#include "pirouette/common/log.h"
#include "pirouette/core/dynamics.h"
#include "pirouette/core/limits.h"
#include "pirouette/core/resample.h"

namespace pirouette::core {

void clampJointAngles(float *theta, int count)
{
	const int n = std::min(count, int(body::kNumDof));
	for (int j = 0; j < n; ++j)
		theta[j] = std::clamp(theta[j], body::kDofs[j].minRad, body::kDofs[j].maxRad);
}

Status FirstOrderModel::build(const LatentModel &vlmm)
{
	const int K = vlmm.prototypes.count;
	tau.assign(size_t(K) * K, -1);
	gamma.assign(size_t(K) * K, 0.f);
	initial.assign(size_t(K), 0.f);
	if (Status s = deriveFirstOrderChain(vlmm.pfsa, tau.data(), gamma.data(), initial.data()); !s)
		return s;
	model = vlmm;
	model.pfsa.states = K;
	model.pfsa.symbols = K;
	model.pfsa.tau = tau.data();
	model.pfsa.gamma = gamma.data();
	model.pfsa.initial = initial.data();
	return validate(model);
}

// ---------------------------------------------------------------------------
// (b) VLMM in the full pose space

Status PoseSpaceVlmmFilter::init(const LatentModel &model, const PoseSpaceConfig &config)
{
	if (Status s = validate(model); !s)
		return s;
	if (Status s = setParticleCount(config.particles); !s)
		return s;
	model_ = model;
	config_ = config;
	J_ = model.layout.thetaCount;
	dim_ = 2 * J_;
	K_ = model.prototypes.count;

	// Push each latent prototype through the GP mean (init time: allocates):
	// theta = m(x), and its per-frame velocity by the chain rule as a finite
	// difference along the latent velocity, theta_dot = m(x + x_dot) - m(x)
	// (independent of the theta_dot feature head, which only training uses).
	std::vector<int> outputs(static_cast<size_t>(J_));
	for (int j = 0; j < J_; ++j)
		outputs[size_t(j)] = model.layout.thetaOffset + j;
	GpMean gp;
	if (Status s = gp.init(model.gp, outputs.data(), J_); !s)
		return s;
	Rng rng(config.seed ^ 0x5eedull);
	const int S = std::max(config.samplesPerPrototype, dim_ + 2);
	const int ld = model.prototypes.dim;
	const int q = ld / 2;
	std::vector<float> x(static_cast<size_t>(ld)), scratch(static_cast<size_t>(2 * ld));
	std::vector<float> y0(static_cast<size_t>(J_)), y1(static_cast<size_t>(J_)), xn(static_cast<size_t>(q));
	protoMean_.assign(size_t(K_) * dim_, 0.f);
	protoChol_.assign(size_t(K_) * dim_ * dim_, 0.f);
	const float vs = model.latentVelocityScale;
	for (int k = 0; k < K_; ++k) {
		Eigen::VectorXd mean = Eigen::VectorXd::Zero(dim_);
		Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(dim_, dim_);
		for (int s = 0; s < S; ++s) {
			sampleFromPrototype(model.prototypes, k, rng, x.data(), scratch.data());
			gp.evaluate(x.data(), y0.data());
			for (int c = 0; c < q; ++c)
				xn[size_t(c)] = x[size_t(c)] + vs * x[size_t(q + c)];
			gp.evaluate(xn.data(), y1.data());
			Eigen::VectorXd v(dim_);
			for (int j = 0; j < J_; ++j) {
				v[j] = y0[size_t(j)];
				v[J_ + j] = y1[size_t(j)] - y0[size_t(j)];
			}
			mean += v;
			cov += v * v.transpose();
		}
		mean /= S;
		cov = cov / S - mean * mean.transpose();
		for (int c = 0; c < dim_; ++c)
			cov(c, c) += c < J_ ? config.thetaVarFloor : 0.01 * config.thetaVarFloor;
		Eigen::LLT<Eigen::MatrixXd> llt(cov);
		if (llt.info() != Eigen::Success)
			return Status::error(-EINVAL, "pose-space VLMM: prototype covariance not SPD");
		const Eigen::MatrixXd L = llt.matrixL();
		for (int r = 0; r < dim_; ++r) {
			protoMean_[size_t(k) * dim_ + r] = float(mean[r]);
			for (int c = 0; c <= r; ++c)
				protoChol_[(size_t(k) * dim_ + r) * dim_ + c] = float(L(r, c));
		}
	}
	const size_t N = size_t(n_);
	p_.allocate(n_, dim_, true);
	joints_.assign(N * J_, 0.f);
	scratch_.assign(size_t(2 * dim_), 0.f);
	labelMass_.assign(size_t(K_), 0.f);
	maskW_.assign(N, 0.f);
	rng_.reseed(config.seed);
	counters_ = {};
	reinitialise(RootHint{});
	counters_.reinitialisations = 0;
	return Status::ok();
}

void PoseSpaceVlmmFilter::clamp(float *theta) const
{
	if (config_.clampToLimits)
		clampJointAngles(theta, J_);
}

PrototypeView PoseSpaceVlmmFilter::prototypes() const
{
	PrototypeView v;
	v.count = K_;
	v.dim = dim_;
	v.means = protoMean_.data();
	v.chol = protoChol_.data();
	return v;
}

PoseBatch PoseSpaceVlmmFilter::poses() const
{
	return detail::batchOf(n_, J_, joints_.data(), p_.quat.data(), p_.pos.data());
}

void PoseSpaceVlmmFilter::reinitialise(const RootHint &hint)
{
	const PrototypeView protos = prototypes();
	for (int i = 0; i < n_; ++i) {
		const PfsaStep st = detail::startParticle(model_.pfsa, K_, rng_);
		p_.label[i] = st.symbol;
		p_.vlmm[i] = st.state;
		float *s = p_.stateOf(i);
		sampleFromPrototype(protos, st.symbol, rng_, s, scratch_.data());
		clamp(s);
		std::copy_n(s, J_, &joints_[size_t(i) * J_]);
		detail::rootFromHint(hint, rng_, p_.quatOf(i), p_.posOf(i));
		p_.weights[i] = 1.f / float(n_);
	}
	counters_.reinitialisations++;
	computePredictions();
}

void PoseSpaceVlmmFilter::computePredictions()
{
	predictedCount_ =
		detail::predictionsByLabel(poses(), p_.weights.data(), p_.label.data(), K_, config_.predictedPoses,
					   labelMass_.data(), maskW_.data(), predicted_);
}

Status PoseSpaceVlmmFilter::predict()
{
	// The same propagation as the latent filter (§5.3, §5.4), in pose space.
	const PrototypeView protos = prototypes();
	detail::PropagationParams params;
	params.lambda = config_.lambda;
	for (int i = 0; i < n_; ++i) {
		float *s = p_.stateOf(i);
		p_.label[i] = detail::propagateParticle(model_.pfsa, protos, params, rng_, p_.vlmm[i], p_.label[i], s,
							scratch_.data(), counters_);
		clamp(s);
		std::copy_n(s, J_, &joints_[size_t(i) * J_]);
		detail::rootRandomWalk(p_.quatOf(i), p_.posOf(i), config_.rootRotSigmaRad, config_.rootPosSigmaMm,
				       rng_);
	}
	computePredictions();
	return Status::ok();
}

int PoseSpaceVlmmFilter::predictedPoses(Pose *out, int max) const
{
	const int n = std::min(max, predictedCount_);
	for (int i = 0; i < n; ++i)
		out[i] = predicted_[i];
	return n;
}

Status PoseSpaceVlmmFilter::update(Scorer &scorer)
{
	if (Status s = detail::weighParticles(scorer, poses(), config_.weightPower, config_.weightEps,
					      p_.divergence.data(), p_.weights.data(), counters_);
	    !s)
		return s;
	detail::estimateFromWeights(poses(), p_.weights.data(), p_.divergence.data(), p_.label.data(), K_,
				    labelMass_.data(), counters_.frames++, estimate_);
	detail::resampleParticles(p_.weights.data(), n_, rng_, p_.indices.data(), p_.fields(), counters_);
	for (int i = 0; i < n_; ++i)
		std::copy_n(p_.stateOf(i), J_, &joints_[size_t(i) * J_]);
	return Status::ok();
}

// ---------------------------------------------------------------------------
// (c), (d) Annealed particle filter in the pose space or the latent space

Status AnnealedParticleFilter::checkConfig(const AnnealingConfig &config)
{
	if (Status s = setParticleCount(config.particles); !s)
		return s;
	if (config.layers < 1 || config.layers > kMaxAnnealingLayers)
		return Status::error(-EINVAL, "APF: layer count outside 1..kMaxAnnealingLayers");
	if (!(config.survivalRate > 0.f && config.survivalRate < 1.f))
		return Status::error(-EINVAL, "APF: survival rate must be in (0, 1)");
	if (!(config.latentSigmaScale > 0.f) || !std::isfinite(config.latentSigmaScale))
		return Status::error(-EINVAL, "APF: latent sigma scale must be positive");
	return Status::ok();
}

void AnnealedParticleFilter::allocate(int stateDim)
{
	p_.allocate(n_, stateDim, false);
	rng_.reseed(config_.seed);
	initialPose_.jointAngleCount = J_;
	counters_ = {};
	reinitialise(RootHint{});
	counters_.reinitialisations = 0;
}

Status AnnealedParticleFilter::init(int jointAngleCount, const AnnealingConfig &config)
{
	if (Status s = checkConfig(config); !s)
		return s;
	if (jointAngleCount < 1 || jointAngleCount > kMaxJointAngles)
		return Status::error(-EINVAL, "APF: joint angle count out of range");
	config_ = config;
	latent_ = false;
	J_ = jointAngleCount;
	sigma_.assign(size_t(J_), config.thetaSigmaRad);
	joints_.clear();
	joints2_.clear();
	allocate(J_);
	return Status::ok();
}

Status AnnealedParticleFilter::init(const LatentModel &model, const AnnealingConfig &config)
{
	if (Status s = checkConfig(config); !s)
		return s;
	if (Status s = validate(model); !s)
		return s;
	const int q = model.gp.latentDim;
	J_ = model.layout.thetaCount;
	if (Status s = gp_.initJointAngles(model); !s)
		return s;
	config_ = config;
	latent_ = true;
	model_ = model;
	// The per-frame latent displacement the prototypes expect along each
	// dimension: E_k[(v x_dot_d)^2] = v^2 (mu_d^2 + Sigma_dd), Sigma_dd the
	// squared row of the Cholesky factor, averaged over the prototypes.
	const PrototypeView &pr = model.prototypes;
	const float v = model.latentVelocityScale;
	sigma_.assign(size_t(q), 0.f);
	for (int d = 0; d < q; ++d) {
		double sum = 0.0;
		for (int k = 0; k < pr.count; ++k) {
			const int r = q + d;
			const double mu = pr.means[size_t(k) * pr.dim + r];
			const float *L = pr.chol + (size_t(k) * pr.dim + r) * pr.dim;
			double var = 0.0;
			for (int c = 0; c <= r; ++c)
				var += double(L[c]) * L[c];
			sum += double(v) * v * (mu * mu + var);
		}
		sigma_[size_t(d)] = config.latentSigmaScale * float(std::sqrt(sum / pr.count));
	}
	const size_t N = size_t(config.particles);
	joints_.assign(N * J_, 0.f);
	joints2_.assign(N * J_, 0.f);
	draw_.assign(size_t(2 * q), 0.f);
	scratch_.assign(size_t(4 * q), 0.f);
	allocate(q);
	return Status::ok();
}

PoseBatch AnnealedParticleFilter::poses() const
{
	return detail::batchOf(n_, J_, latent_ ? joints_.data() : p_.state.data(), p_.quat.data(), p_.pos.data());
}

void AnnealedParticleFilter::jointsFromState(int i)
{
	if (latent_)
		gp_.evaluate(p_.stateOf(i), &joints_[size_t(i) * J_]);
	else if (config_.clampToLimits)
		clampJointAngles(p_.stateOf(i), J_);
}

void AnnealedParticleFilter::reinitialise(const RootHint &hint)
{
	for (int i = 0; i < n_; ++i) {
		float *t = p_.stateOf(i);
		if (latent_) {
			// x from the prototype the PFSA starts in (x_dot dropped: no dynamics).
			const PfsaStep st = detail::startParticle(model_.pfsa, model_.prototypes.count, rng_);
			sampleFromPrototype(model_.prototypes, st.symbol, rng_, draw_.data(), scratch_.data());
			std::copy_n(draw_.data(), p_.dim, t);
		} else {
			for (int j = 0; j < J_; ++j)
				t[j] = initialPose_.jointAngles[j] + config_.thetaSigmaRad * rng_.normal();
		}
		jointsFromState(i);
		detail::rootFromHint(hint, rng_, p_.quatOf(i), p_.posOf(i));
		p_.weights[i] = 1.f / float(n_);
	}
	counters_.reinitialisations++;
}

Status AnnealedParticleFilter::predict() { return Status::ok(); }

int AnnealedParticleFilter::predictedPoses(Pose *out, int max) const
{
	// No dynamics to predict with: the particles' current mean (after a
	// re-initialisation, the hinted start rather than the stale estimate).
	if (max < 1)
		return 0;
	out[0] = Pose{};
	detail::weightedMeanPose(poses(), p_.weights.data(), out[0]);
	return 1;
}

void AnnealedParticleFilter::diffuse(float scale)
{
	const float sp = config_.rootPosSigmaMm * scale;
	const float sr = config_.rootRotSigmaRad * scale;
	for (int i = 0; i < n_; ++i) {
		float *t = p_.stateOf(i);
		for (int d = 0; d < p_.dim; ++d)
			t[d] += sigma_[size_t(d)] * scale * rng_.normal();
		jointsFromState(i);
		detail::rootRandomWalk(p_.quatOf(i), p_.posOf(i), sr, sp, rng_);
	}
}

void AnnealedParticleFilter::resample()
{
	detail::ParticleFields fields = p_.fields();
	if (latent_)
		fields.add(joints_, joints2_, J_);
	detail::resampleParticles(p_.weights.data(), n_, rng_, p_.indices.data(), fields, counters_);
}

namespace {
// w_i = exp(-beta (D_i - Dmin)), normalised; returns the ESS.
float annealWeights(const float *d, int n, float beta, float dmin, float *w)
{
	double total = 0.0;
	for (int i = 0; i < n; ++i) {
		w[i] = std::isfinite(d[i]) ? std::exp(-beta * (d[i] - dmin)) : 0.f;
		total += w[i];
	}
	if (!(total > 0.0))
		return 0.f;
	const float inv = float(1.0 / total);
	for (int i = 0; i < n; ++i)
		w[i] *= inv;
	return effectiveSampleSize(w, n);
}
} // namespace

Status AnnealedParticleFilter::update(Scorer &scorer)
{
	float scale = 1.f;
	const float shrink = std::sqrt(config_.survivalRate);
	const float target = config_.survivalRate * float(n_);
	for (int m = 0; m < config_.layers; ++m) {
		diffuse(scale);
		if (Status s = scorer.score(poses(), p_.divergence.data()); !s)
			return s;
		float dmin = INFINITY;
		for (int i = 0; i < n_; ++i)
			if (std::isfinite(p_.divergence[i]))
				dmin = std::min(dmin, p_.divergence[i]);
		if (!std::isfinite(dmin)) {
			std::fill(p_.weights.begin(), p_.weights.end(), 1.f / float(n_));
			counters_.degenerateWeights++;
		} else {
			// Bisection on log beta for ESS(beta) = alpha N (ESS falls as beta grows).
			float lo = -12.f, hi = 12.f;
			for (int it = 0; it < 30; ++it) {
				const float mid = 0.5f * (lo + hi);
				if (annealWeights(p_.divergence.data(), n_, std::exp(mid), dmin, p_.weights.data()) >
				    target)
					lo = mid;
				else
					hi = mid;
			}
			annealWeights(p_.divergence.data(), n_, std::exp(0.5f * (lo + hi)), dmin, p_.weights.data());
		}
		if (m == config_.layers - 1)
			detail::estimateFromWeights(poses(), p_.weights.data(), p_.divergence.data(), nullptr, 0,
						    nullptr, counters_.frames, estimate_);
		resample();
		scale *= shrink;
	}
	counters_.frames++;
	return Status::ok();
}

} // namespace pirouette::core
