// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/kl.h"

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

using namespace pirouette::core;

namespace {

template<int D>
Gaussian<D> randomGaussian(std::mt19937 &gen, double meanScale, double covScale)
{
	std::normal_distribution<double> n(0.0, 1.0);
	Gaussian<D> g;
	Eigen::Matrix<double, D, D> A;
	for (int r = 0; r < D; ++r) {
		g.mean[r] = float(meanScale * n(gen));
		for (int c = 0; c < D; ++c)
			A(r, c) = n(gen);
	}
	Eigen::Matrix<double, D, D> S =
		covScale * (A * A.transpose() / D + 0.3 * Eigen::Matrix<double, D, D>::Identity());
	g.cov = S.template cast<float>();
	return g;
}

// A Gaussian's log-density with its Cholesky factor computed once (the
// Monte-Carlo loops below evaluate it hundreds of thousands of times).
template<int D>
struct Density {
	using Vec = Eigen::Matrix<double, D, 1>;
	using Mat = Eigen::Matrix<double, D, D>;
	Vec mean;
	Mat L;           // cov = L L^T
	double constant; // -1/2 (ln |cov| + D ln 2 pi)

	explicit Density(const Gaussian<D> &g)
	{
		mean = g.mean.template cast<double>();
		Eigen::LLT<Mat> llt(g.cov.template cast<double>());
		L = llt.matrixL();
		double logDet = 0;
		for (int i = 0; i < D; ++i)
			logDet += 2 * std::log(L(i, i));
		constant = -0.5 * (logDet + D * std::log(2 * M_PI));
	}
	double log(const Vec &x) const
	{
		const Vec z = L.template triangularView<Eigen::Lower>().solve(x - mean);
		return constant - 0.5 * z.squaredNorm();
	}
	Vec sample(std::mt19937 &gen, std::normal_distribution<double> &nd) const
	{
		Vec z;
		for (int c = 0; c < D; ++c)
			z[c] = nd(gen);
		return mean + L * z;
	}
};

template<int D>
double logDensity(const Gaussian<D> &g, const Eigen::Matrix<double, D, 1> &x)
{
	return Density<D>(g).log(x);
}

struct McEstimate {
	double mean = 0, standardError = 0;
	int samples = 0;
};

// E_f[ln f(x) - ln g(x)] by sampling x ~ f, with its standard error: in
// batches of 5,000 until 5 standard errors are within 3 % + 0.02 of the
// estimate (the precision the tests claim), at most maxSamples. Sampling
// only as long as the tolerance needs keeps the test fast under ASan.
template<int D>
McEstimate monteCarloKl(const Gaussian<D> &f, const Gaussian<D> &g, int maxSamples, std::mt19937 &gen)
{
	std::normal_distribution<double> nd(0.0, 1.0);
	const Density<D> df(f), dg(g);
	double sum = 0, sum2 = 0;
	McEstimate e;
	while (e.samples < maxSamples) {
		for (int i = 0; i < 5000; ++i) {
			const auto x = df.sample(gen, nd);
			const double v = df.log(x) - dg.log(x);
			sum += v;
			sum2 += v * v;
		}
		e.samples += 5000;
		e.mean = sum / e.samples;
		e.standardError = std::sqrt(std::max(0.0, sum2 / e.samples - e.mean * e.mean) / e.samples);
		if (5 * e.standardError < 0.03 * e.mean + 0.02)
			break;
	}
	return e;
}

// Eq. (7) exactly as printed in the paper.
template<int D>
double printedEq7(const Gaussian<D> &f, const Gaussian<D> &g)
{
	const Eigen::Matrix<double, D, D> Sf = f.cov.template cast<double>(), Sg = g.cov.template cast<double>();
	const Eigen::Matrix<double, D, 1> d = (g.mean - f.mean).template cast<double>();
	const Eigen::Matrix<double, D, D> SfInv = Sf.inverse();
	return 0.5 * (std::log(Sf.determinant() / Sg.determinant()) - D + (SfInv * Sg).trace() + d.dot(SfInv * d));
}

// The closed form against a Monte-Carlo estimate of E_f[ln f - ln g]: the
// closed form must lie within 5 standard errors of the estimate (a false
// failure needs a > 5-sigma draw; the seeds are fixed, so it is reproducible
// either way), and 5 standard errors must be inside 3 % + 0.02 of the value
// (asserted: the precision the test claims). Where the two directions differ
// by more than twice that, the reversed direction must be rejected: at
// least 3 of the 4 random pairs per dimension are that asymmetric.
template<int D>
void checkAgainstMonteCarlo(unsigned seed)
{
	std::mt19937 gen(seed);
	int told = 0;
	for (int trial = 0; trial < 4; ++trial) {
		const Gaussian<D> f = randomGaussian<D>(gen, 0.7, 1.0);
		const Gaussian<D> g = randomGaussian<D>(gen, 0.7, 1.5);
		const double closed = klDivergence<D>(f, g);
		const double reversed = klDivergence<D>(g, f);
		const McEstimate mc = monteCarloKl<D>(f, g, 200000, gen);
		const double tol = 5 * mc.standardError;
		ASSERT_LT(tol, 0.03 * mc.mean + 0.02) << "D=" << D << " trial " << trial << ": too few samples";
		EXPECT_NEAR(closed, mc.mean, tol) << "D=" << D << " trial " << trial;
		printf("D=%d trial %d: closed %.4f reversed %.4f mc %.4f se %.4f n %d\n", D, trial, closed, reversed,
		       mc.mean, mc.standardError, mc.samples);
		if (std::fabs(closed - reversed) > 2 * tol) {
			told++;
			EXPECT_GT(std::fabs(reversed - mc.mean), tol) << "D=" << D << " trial " << trial;
		}
	}
	EXPECT_GE(told, 3) << "D=" << D << ": the pairs do not test the direction";
}

} // namespace

TEST(Kl, ZeroForIdenticalGaussians)
{
	std::mt19937 gen(1);
	const auto f = randomGaussian<3>(gen, 1.0, 1.0);
	EXPECT_NEAR(klDivergence<3>(f, f), 0.0f, 1e-5f);
}

TEST(Kl, ClosedFormMatchesMonteCarlo3d) { checkAgainstMonteCarlo<3>(11); }
TEST(Kl, ClosedFormMatchesMonteCarlo6d) { checkAgainstMonteCarlo<6>(12); }

TEST(Kl, PrintedEquation7IsTheReverseDirection)
{
	// Documents the erratum: eq. (7) as printed is D_KL(g || f), not D_KL(f || g).
	std::mt19937 gen(3);
	const auto f = randomGaussian<3>(gen, 1.0, 0.5);
	const auto g = randomGaussian<3>(gen, 1.0, 2.0);
	const double fg = klDivergence<3>(f, g);
	const double gf = klDivergence<3>(g, f);
	ASSERT_GT(std::fabs(fg - gf), 0.1); // asymmetric enough to tell apart
	EXPECT_NEAR(printedEq7<3>(f, g), gf, 1e-3 * gf + 1e-4);
}

TEST(Kl, KnownOneDimensionalValue)
{
	// KL(N(0,1) || N(1,4)) = ln 2 + (1 + 1)/8 - 1/2
	Gaussian<1> f, g;
	f.mean << 0.f;
	f.cov << 1.f;
	g.mean << 1.f;
	g.cov << 4.f;
	EXPECT_NEAR(klDivergence<1>(f, g), std::log(2.0) + 2.0 / 8.0 - 0.5, 1e-6);
}

TEST(Kl, NotPositiveDefiniteIsInfinite)
{
	Gaussian<3> f, g;
	g.cov(2, 2) = -1.f;
	EXPECT_TRUE(std::isinf(klDivergence<3>(f, g)));
	PreparedGaussian<3> p;
	EXPECT_FALSE(prepareGaussian<3>(g.mean, g.cov, p));
}

TEST(Kl, MixtureApproximationMatchesMonteCarloForSeparatedBlobs)
{
	// Eq. (6): for well-separated, one-to-one matched blobs the approximation
	// approaches the true mixture KL.
	std::mt19937 gen(5);
	std::normal_distribution<double> nd(0.0, 1.0);
	constexpr int n = 3;
	Gaussian<3> f[n], g[n];
	const float alpha[n] = { 0.5f, 0.3f, 0.2f };
	const float beta[n] = { 0.4f, 0.35f, 0.25f };
	float blobKl[n];
	for (int i = 0; i < n; ++i) {
		f[i] = randomGaussian<3>(gen, 0.0, 0.05);
		g[i] = randomGaussian<3>(gen, 0.0, 0.06);
		f[i].mean += Eigen::Vector3f(20.f * i, 0, 0);
		g[i].mean = f[i].mean + Eigen::Vector3f(0.1f, -0.05f, 0.08f);
		blobKl[i] = klDivergence<3>(f[i], g[i]);
	}
	const double approx = mixtureKl(n, alpha, beta, blobKl);
	std::vector<Density<3>> df, dg;
	for (int i = 0; i < n; ++i) {
		df.emplace_back(f[i]);
		dg.emplace_back(g[i]);
	}
	auto logMix = [&](const std::vector<Density<3>> &c, const float *w, const Eigen::Vector3d &x) {
		double m = -INFINITY, terms[n];
		for (int i = 0; i < n; ++i) {
			terms[i] = std::log(w[i]) + c[size_t(i)].log(x);
			m = std::max(m, terms[i]);
		}
		double s = 0;
		for (double t : terms)
			s += std::exp(t - m);
		return m + std::log(s);
	};
	std::discrete_distribution<int> pick(alpha, alpha + n);
	// The tolerance is the approximation's own error (eq. (6) is not exact),
	// not sampling noise: the sample count only has to make the noise small
	// against it, which is asserted.
	double sum = 0, sum2 = 0;
	const int samples = 50000;
	for (int s = 0; s < samples; ++s) {
		const Eigen::Vector3d x = df[size_t(pick(gen))].sample(gen, nd);
		const double v = logMix(df, alpha, x) - logMix(dg, beta, x);
		sum += v;
		sum2 += v * v;
	}
	const double mc = sum / samples;
	const double se = std::sqrt(std::max(0.0, sum2 / samples - mc * mc) / samples);
	const double tol = 0.05 * mc + 0.02;
	ASSERT_LT(5 * se, 0.5 * tol) << "too few samples for the tolerance";
	EXPECT_NEAR(approx, mc, tol);
}

TEST(Kl, MixtureIgnoresEmptyBlobsAndClampsAtZero)
{
	const float alpha[2] = { 1.f, 0.f };
	const float beta[2] = { 1.f, 1.f };
	const float kl[2] = { 0.f, 100.f };
	EXPECT_FLOAT_EQ(mixtureKl(2, alpha, beta, kl), 0.f);
	const float alpha2[2] = { 0.5f, 0.5f };
	const float beta2[2] = { 0.9f, 0.9f }; // ln(0.5/0.9) < 0
	const float kl0[2] = { 0.f, 0.f };
	EXPECT_FLOAT_EQ(mixtureKl(2, alpha2, beta2, kl0), 0.f);
}
