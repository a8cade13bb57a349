// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/kl.h"

#include <cmath>
#include <random>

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

template<int D>
double logDensity(const Gaussian<D> &g, const Eigen::Matrix<double, D, 1> &x)
{
	const Eigen::Matrix<double, D, D> S = g.cov.template cast<double>();
	const Eigen::Matrix<double, D, 1> d = x - g.mean.template cast<double>();
	Eigen::LLT<Eigen::Matrix<double, D, D>> llt(S);
	const double maha = d.dot(llt.solve(d));
	double logDet = 0;
	for (int i = 0; i < D; ++i)
		logDet += 2 * std::log(llt.matrixLLT()(i, i));
	return -0.5 * (maha + logDet + D * std::log(2 * M_PI));
}

// E_f[ln f(x) - ln g(x)] by sampling x ~ f.
template<int D>
double monteCarloKl(const Gaussian<D> &f, const Gaussian<D> &g, int n, std::mt19937 &gen)
{
	std::normal_distribution<double> nd(0.0, 1.0);
	Eigen::LLT<Eigen::Matrix<double, D, D>> llt(f.cov.template cast<double>());
	const Eigen::Matrix<double, D, D> L = llt.matrixL();
	double sum = 0;
	for (int i = 0; i < n; ++i) {
		Eigen::Matrix<double, D, 1> z;
		for (int c = 0; c < D; ++c)
			z[c] = nd(gen);
		const Eigen::Matrix<double, D, 1> x = f.mean.template cast<double>() + L * z;
		sum += logDensity(f, x) - logDensity(g, x);
	}
	return sum / n;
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

template<int D>
void checkAgainstMonteCarlo(unsigned seed)
{
	std::mt19937 gen(seed);
	for (int trial = 0; trial < 4; ++trial) {
		const Gaussian<D> f = randomGaussian<D>(gen, 0.7, 1.0);
		const Gaussian<D> g = randomGaussian<D>(gen, 0.7, 1.5);
		const double closed = klDivergence<D>(f, g);
		const double mc = monteCarloKl<D>(f, g, 100000, gen);
		// MC standard error is ~ sqrt(var/n); 3% + 0.02 absolute is > 4 sigma here.
		EXPECT_NEAR(closed, mc, 0.03 * mc + 0.02) << "D=" << D << " trial " << trial;
	}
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
	auto logMix = [&](const Gaussian<3> *c, const float *w, const Eigen::Vector3d &x) {
		double m = -INFINITY, terms[n];
		for (int i = 0; i < n; ++i) {
			terms[i] = std::log(w[i]) + logDensity<3>(c[i], x);
			m = std::max(m, terms[i]);
		}
		double s = 0;
		for (double t : terms)
			s += std::exp(t - m);
		return m + std::log(s);
	};
	std::discrete_distribution<int> pick(alpha, alpha + n);
	double sum = 0;
	const int samples = 60000;
	for (int s = 0; s < samples; ++s) {
		const int i = pick(gen);
		Eigen::LLT<Eigen::Matrix3d> llt(f[i].cov.cast<double>());
		Eigen::Vector3d z(nd(gen), nd(gen), nd(gen));
		const Eigen::Vector3d x = f[i].mean.cast<double>() + llt.matrixL() * z;
		sum += logMix(f, alpha, x) - logMix(g, beta, x);
	}
	const double mc = sum / samples;
	EXPECT_NEAR(approx, mc, 0.05 * mc + 0.02);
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
