// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace pirouette::core {

// Kullback-Leibler divergence between Gaussian blobs and between blob
// mixtures (paper §6.2, eqs. (6)-(7)).
//
// Direction: we compute D_KL(F || G) with F the mixture generated from a
// particle and G the image evidence, as the text of §6.2 says. Eq. (7) as
// printed, 1/2 (ln|Sf|/|Sg| - d + tr(Sf^-1 Sg) + (mg-mf)^T Sf^-1 (mg-mf)), is
// the closed form of D_KL(g || f) -- the roles of f and g are swapped. We use
// the standard closed form of D_KL(f || g):
//
//   1/2 ( ln |Sg|/|Sf| - d + tr(Sg^-1 Sf) + (mg - mf)^T Sg^-1 (mg - mf) )
//
// which is also the cheaper one on the hot path: only the evidence blobs need
// an inverse and a log-determinant, and those are computed once per frame
// (prepare()), not once per particle. tests/tracker/core/kl_test.cpp checks it
// against a Monte-Carlo estimate of E_f[ln f - ln g].

template<int D>
struct Gaussian {
	using Vec = Eigen::Matrix<float, D, 1>;
	using Mat = Eigen::Matrix<float, D, D>;
	Vec mean = Vec::Zero();
	Mat cov = Mat::Identity();
};

// A Gaussian with its inverse covariance and log-determinant precomputed.
template<int D>
struct PreparedGaussian {
	using Vec = Eigen::Matrix<float, D, 1>;
	using Mat = Eigen::Matrix<float, D, D>;
	Vec mean = Vec::Zero();
	Mat cov = Mat::Identity();
	Mat covInv = Mat::Identity();
	float logDet = 0.f;
	bool valid = false; // false when cov is not symmetric positive definite
};

// Fixed-size Cholesky: allocation-free. Returns false when cov is not SPD.
template<int D>
bool prepareGaussian(const typename Gaussian<D>::Vec &mean, const typename Gaussian<D>::Mat &cov,
		     PreparedGaussian<D> &out)
{
	out.mean = mean;
	out.cov = cov;
	Eigen::LLT<Eigen::Matrix<float, D, D>> llt(cov);
	if (llt.info() != Eigen::Success) {
		out.valid = false;
		return false;
	}
	float logDet = 0.f;
	for (int i = 0; i < D; ++i) {
		const float l = llt.matrixLLT()(i, i);
		if (!(l > 0.f)) {
			out.valid = false;
			return false;
		}
		logDet += 2.f * std::log(l);
	}
	out.covInv = llt.solve(Eigen::Matrix<float, D, D>::Identity());
	out.logDet = logDet;
	out.valid = true;
	return true;
}

// The closed form of D_KL(f || g), unclamped: f by its mean, covariance and
// log|Sf|; g by its mean, inverse covariance and log|Sg| (what the evidence
// stage prepares once per frame, evidence::BlobMixture). The one
// implementation of the formula: the likelihood the tracker runs
// (blob_scorer.cpp) calls it, and kl_test.cpp checks it against Monte Carlo.
template<int D>
float gaussianKl(const Eigen::Matrix<float, D, 1> &meanF, const Eigen::Matrix<float, D, D> &covF, float logDetF,
		 const Eigen::Matrix<float, D, 1> &meanG, const Eigen::Matrix<float, D, D> &covInvG, float logDetG)
{
	const Eigen::Matrix<float, D, 1> diff = meanG - meanF;
	// tr(Sg^-1 Sf) = sum_ij (Sg^-1)_ij (Sf)_ji; both symmetric.
	const float trace = covInvG.cwiseProduct(covF).sum();
	const float maha = diff.dot(covInvG * diff);
	return 0.5f * (logDetG - logDetF - float(D) + trace + maha);
}

// D_KL(N(mf, vf I) || N(mg, vg I)) in D dimensions, unclamped: the colour part
// of a blob (isotropic colour Gaussians, BlobShape::colourVar). vf, vg > 0.
template<int D>
float isotropicKl(const Eigen::Matrix<float, D, 1> &meanF, float varF, const Eigen::Matrix<float, D, 1> &meanG,
		  float varG)
{
	const float d = float(D);
	const Eigen::Matrix<float, D, 1> diff = meanG - meanF;
	return 0.5f * (d * std::log(varG / varF) - d + d * varF / varG + diff.squaredNorm() / varG);
}

// D_KL(f || g) for f given by mean, covariance and log|Sf|, g prepared.
// Clamped at 0 (rounding can make it slightly negative for f == g).
template<int D>
float klDivergence(const typename Gaussian<D>::Vec &meanF, const typename Gaussian<D>::Mat &covF, float logDetF,
		   const PreparedGaussian<D> &g)
{
	const float kl = gaussianKl<D>(meanF, covF, logDetF, g.mean, g.covInv, g.logDet);
	return kl > 0.f ? kl : 0.f;
}

// Convenience (not for the hot path): D_KL(f || g) of two plain Gaussians.
// Returns +inf when either covariance is not SPD.
template<int D>
float klDivergence(const Gaussian<D> &f, const Gaussian<D> &g)
{
	PreparedGaussian<D> pf, pg;
	if (!prepareGaussian<D>(f.mean, f.cov, pf) || !prepareGaussian<D>(g.mean, g.cov, pg))
		return INFINITY;
	return klDivergence<D>(f.mean, f.cov, pf.logDet, pg);
}

// Eq. (6), Goldberger et al.'s approximation for non-overlapping clusters
// matched one to one (blob i of F <-> blob i of G, both generated from the
// same appearance model):
//   D_KL(F || G) ~= sum_i alpha_i ( D_KL(f_i || g_i) + ln(alpha_i / beta_i) ).
// Blobs with alpha_i == 0 contribute nothing; beta_i == 0 with alpha_i > 0 is
// floored at betaFloor (an evidence blob with no support should cost a lot,
// not infinity). The sum is clamped at 0: the ln-term can make the
// approximation slightly negative, and the weight mapping needs D >= 0.
//
// The weighted form: each blob's term is weighted by w_i instead of alpha_i,
//   sum_i w_i ( D_KL(f_i || g_i) + ln(alpha_i / beta_i) ),
// which is eq. (6) for w == alpha (BlobScorerConfig::blobWeightExponent says
// why another w). Blobs with alpha_i == 0 or w_i == 0 contribute nothing.
inline float mixtureKl(int n, const float *weight, const float *alpha, const float *beta, const float *blobKl,
		       float betaFloor)
{
	float sum = 0.f;
	for (int i = 0; i < n; ++i) {
		const float a = alpha[i];
		const float w = weight[i];
		if (!(a > 0.f) || !(w > 0.f))
			continue;
		const float b = beta[i] > betaFloor ? beta[i] : betaFloor;
		sum += w * (blobKl[i] + std::log(a / b));
	}
	return sum > 0.f ? sum : 0.f;
}

inline float mixtureKl(int n, const float *alpha, const float *beta, const float *blobKl, float betaFloor = 1e-6f)
{
	return mixtureKl(n, alpha, alpha, beta, blobKl, betaFloor);
}

// The per-blob weights of the weighted form: w_i proportional to
// alpha_i^gamma, scaled so that sum w = sum alpha (the divergence keeps its
// scale). gamma = 1 gives w = alpha exactly (eq. (6) as printed), gamma = 0
// equal weights. Blobs with alpha_i <= 0 get w_i = 0. Returns false (w all
// 0) when gamma is not finite and >= 0 or no alpha_i > 0.
inline bool blobTermWeights(int n, const float *alpha, float gamma, float *w)
{
	const bool okGamma = std::isfinite(gamma) && gamma >= 0.f;
	double sumAlpha = 0.0, sumPow = 0.0;
	for (int i = 0; i < n; ++i) {
		w[i] = 0.f;
		if (!okGamma || !(alpha[i] > 0.f))
			continue;
		w[i] = gamma == 1.f ? alpha[i] : std::pow(alpha[i], gamma);
		sumAlpha += alpha[i];
		sumPow += w[i];
	}
	if (!(sumPow > 0.0)) {
		for (int i = 0; i < n; ++i)
			w[i] = 0.f;
		return false;
	}
	if (gamma != 1.f)
		for (int i = 0; i < n; ++i)
			w[i] = float(double(w[i]) * sumAlpha / sumPow);
	return true;
}

} // namespace pirouette::core
