// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/gp_mean.h"

#include <cmath>

namespace pirouette::core {

Status GpMean::init(const GpPredictorView &gp, const int *outputs, int outputCount)
{
	if (gp.latentDim < 1 || gp.latentDim > kMaxLatentDim || gp.pseudoCount < 1 ||
	    gp.pseudoCount > kMaxPseudoInputs || outputCount < 1 || outputCount > kMaxFeatureDim)
		return Status::error(-EINVAL, "GP mean: dimensions out of range");
	q_ = gp.latentDim;
	m_ = gp.pseudoCount;
	outputs_ = outputCount;
	alphaRbf_ = gp.alphaRbf;
	halfGamma_ = 0.5f * gp.gamma;
	alphaBias_ = gp.alphaBias;
	pseudo_.assign(gp.pseudoInputs, gp.pseudoInputs + size_t(m_) * q_);
	weights_.assign(size_t(m_) * outputs_, 0.f);
	scale_.assign(outputs_, 1.f);
	offset_.assign(outputs_, 0.f);
	biasOut_.assign(outputs_, 0.f);
	for (int o = 0; o < outputs_; ++o) {
		const int d = outputs[o];
		if (d < 0 || d >= gp.featureDim)
			return Status::error(-EINVAL, "GP mean: output index outside the feature vector");
		if (gp.outputScale)
			scale_[o] = gp.outputScale[d];
		if (gp.outputMean)
			offset_[o] = gp.outputMean[d];
		double bias = 0.0;
		for (int j = 0; j < m_; ++j) {
			const float w = gp.meanWeights[size_t(j) * gp.featureDim + d];
			weights_[size_t(j) * outputs_ + o] = w;
			bias += w;
		}
		biasOut_[o] = float(alphaBias_ * bias);
	}
	return Status::ok();
}

Status GpMean::initJointAngles(const LatentModel &model)
{
	const int n = model.layout.thetaCount;
	if (n < 1 || n > kMaxJointAngles)
		return Status::error(-EINVAL, "GP mean: joint angle count out of range");
	int outputs[kMaxJointAngles];
	for (int j = 0; j < n; ++j)
		outputs[j] = model.layout.thetaOffset + j;
	return init(model.gp, outputs, n);
}

void GpMean::evaluate(const float *x, float *out) const
{
	// The kernel's bias term contributes alphaBias * sum_j W_j, precomputed.
	float acc[kMaxFeatureDim];
	for (int o = 0; o < outputs_; ++o)
		acc[o] = 0.f;
	const float *u = pseudo_.data();
	const float *w = weights_.data();
	for (int j = 0; j < m_; ++j, u += q_, w += outputs_) {
		float d2 = 0.f;
		for (int c = 0; c < q_; ++c) {
			const float d = x[c] - u[c];
			d2 += d * d;
		}
		const float k = std::exp(-halfGamma_ * d2);
		for (int o = 0; o < outputs_; ++o)
			acc[o] += k * w[o];
	}
	for (int o = 0; o < outputs_; ++o)
		out[o] = (alphaRbf_ * acc[o] + biasOut_[o]) * scale_[o] + offset_[o];
}

Status GpVariance::init(const GpPredictorView &gp)
{
	q_ = m_ = 0;
	if (!gp.varianceMatrix)
		return Status::ok();
	if (gp.latentDim < 1 || gp.latentDim > kMaxLatentDim || gp.pseudoCount < 1 || gp.pseudoCount > kMaxPseudoInputs)
		return Status::error(-EINVAL, "GP variance: dimensions out of range");
	q_ = gp.latentDim;
	m_ = gp.pseudoCount;
	alphaRbf_ = gp.alphaRbf;
	halfGamma_ = 0.5f * gp.gamma;
	// k(x, x) = alphaRbf + alphaBias (+ the noise 1/beta); the bias part of
	// k(x, u) is constant and folded into V's sums below.
	prior_ = gp.alphaRbf + gp.alphaBias + (gp.beta > 0.f ? 1.f / gp.beta : 0.f);
	pseudo_.assign(gp.pseudoInputs, gp.pseudoInputs + size_t(m_) * q_);
	variance_.assign(gp.varianceMatrix, gp.varianceMatrix + size_t(m_) * m_);
	k_.assign(size_t(m_), 0.f);
	biasK_ = gp.alphaBias;
	return Status::ok();
}

float GpVariance::evaluate(const float *x)
{
	if (m_ == 0)
		return NAN;
	const float *u = pseudo_.data();
	for (int j = 0; j < m_; ++j, u += q_) {
		float d2 = 0.f;
		for (int c = 0; c < q_; ++c) {
			const float d = x[c] - u[c];
			d2 += d * d;
		}
		k_[size_t(j)] = alphaRbf_ * std::exp(-halfGamma_ * d2) + biasK_;
	}
	double quad = 0.0;
	const float *v = variance_.data();
	for (int i = 0; i < m_; ++i, v += m_) {
		float row = 0.f;
		for (int j = 0; j < m_; ++j)
			row += v[j] * k_[size_t(j)];
		quad += double(k_[size_t(i)]) * double(row);
	}
	return float(double(prior_) - quad);
}

} // namespace pirouette::core
