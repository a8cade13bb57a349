// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/cluster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace pirouette::learn {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

double logGauss(const VectorXd &diff, const MatrixXd &cov)
{
	const Eigen::LLT<MatrixXd> L(cov);
	if (L.info() != Eigen::Success)
		return -std::numeric_limits<double>::infinity();
	const VectorXd z = L.matrixL().solve(diff);
	const double logdet = 2.0 * L.matrixLLT().diagonal().array().log().sum();
	return -0.5 * (z.squaredNorm() + logdet + static_cast<double>(diff.size()) * std::log(2.0 * M_PI));
}

// Index of the (a, b), a <= b entry of a symmetric d x d matrix in vech order.
inline int vechIndex(int a, int b, int d)
{
	if (a > b)
		std::swap(a, b);
	return a * d - a * (a - 1) / 2 + (b - a);
}

// Projects a symmetric matrix onto {eigenvalues >= floor}.
MatrixXd clampEigen(const MatrixXd &S, double floor)
{
	Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (S + S.transpose()));
	const VectorXd ev = es.eigenvalues().cwiseMax(floor);
	return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

double dataScale(const MatrixXd &X)
{
	const MatrixXd c = X.rowwise() - X.colwise().mean();
	return std::max(1e-12, c.squaredNorm() / std::max<double>(1, X.rows() - 1) / X.cols());
}

} // namespace

MatrixXd componentLogDensities(const MatrixXd &X, const std::vector<MatrixXd> &C, const Mixture &mix)
{
	const Eigen::Index n = X.rows();
	const int k = mix.size();
	MatrixXd lp(n, k);
	for (int m = 0; m < k; ++m) {
		if (C.empty()) {
			const Eigen::LLT<MatrixXd> L(mix.covs[m]);
			const double logdet = 2.0 * L.matrixLLT().diagonal().array().log().sum();
			const MatrixXd diff = (X.rowwise() - mix.means.row(m)).transpose();
			const MatrixXd z = L.matrixL().solve(diff);
			lp.col(m) = -0.5 * (z.colwise().squaredNorm().array() + logdet +
					    static_cast<double>(X.cols()) * std::log(2.0 * M_PI));
		} else {
			for (Eigen::Index i = 0; i < n; ++i)
				lp(i, m) = logGauss((X.row(i) - mix.means.row(m)).transpose(), mix.covs[m] + C[i]);
		}
	}
	return lp;
}

double emIteration(const MatrixXd &X, const std::vector<MatrixXd> &C, Mixture &mix, const ClusterOptions &o)
{
	const Eigen::Index n = X.rows();
	const int d = static_cast<int>(X.cols());
	const int k = mix.size();
	// E-step
	MatrixXd P = componentLogDensities(X, C, mix);
	P.array().rowwise() += mix.weights.transpose().array().log();
	const VectorXd mx = P.rowwise().maxCoeff();
	P.colwise() -= mx;
	P = P.array().exp();
	const VectorXd rs = P.rowwise().sum();
	const double loglik = (mx.array() + rs.array().log()).sum();
	P.array().colwise() /= rs.array();

	// Weights
	const VectorXd nm = P.colwise().sum().transpose();
	const double nPar = d + 0.5 * d * (d + 1);
	VectorXd w = o.annihilate ? VectorXd((nm.array() - 0.5 * nPar).cwiseMax(0.0)) : nm;
	if (w.sum() <= 0) // nothing supported: keep the strongest
		w[Eigen::Index(std::max_element(nm.data(), nm.data() + k) - nm.data())] = 1;
	w /= w.sum();

	const double reg = o.regularization * dataScale(X);
	const int nv = d * (d + 1) / 2;
	Mixture out;
	std::vector<int> keep;
	for (int m = 0; m < k; ++m)
		if (w[m] > 0)
			keep.push_back(m);
	out.weights.resize(keep.size());
	out.means.resize(keep.size(), d);
	out.covs.resize(keep.size());
	for (size_t kk = 0; kk < keep.size(); ++kk) {
		const int m = keep[kk];
		out.weights[kk] = w[m];
		std::vector<Eigen::Index> idx;
		for (Eigen::Index i = 0; i < n; ++i)
			if (P(i, m) > o.minResponsibility)
				idx.push_back(i);
		VectorXd mu = mix.means.row(m).transpose();
		MatrixXd S = mix.covs[m];
		if (C.empty()) {
			// Plain EM closed forms: what eq. (3) and (4) reduce to with C_n = 0.
			double sw = 0;
			mu.setZero();
			for (auto i : idx) {
				mu += P(i, m) * X.row(i).transpose();
				sw += P(i, m);
			}
			mu /= sw;
			S.setZero();
			for (auto i : idx) {
				const VectorXd e = X.row(i).transpose() - mu;
				S += P(i, m) * e * e.transpose();
			}
			S /= sw;
		} else {
			for (int it = 0; it < o.covIterations; ++it) {
				std::vector<MatrixXd> Ainv(idx.size());
				for (size_t j = 0; j < idx.size(); ++j)
					Ainv[j] = (S + C[idx[j]]).inverse();
				// eq. (3)
				MatrixXd lhs = MatrixXd::Zero(d, d);
				VectorXd rhs = VectorXd::Zero(d);
				for (size_t j = 0; j < idx.size(); ++j) {
					const double p = P(idx[j], m);
					lhs += p * Ainv[j];
					rhs += p * Ainv[j] * X.row(idx[j]).transpose();
				}
				mu = lhs.ldlt().solve(rhs);
				// eq. (4) as a linear system in the d(d+1)/2 free entries of Sigma:
				// sum_n P A^-1 Sigma A^-1 = sum_n P A^-1 ((x - mu)(x - mu)^T - C_n) A^-1.
				MatrixXd Mlin = MatrixXd::Zero(nv, nv);
				MatrixXd R = MatrixXd::Zero(d, d);
				for (size_t j = 0; j < idx.size(); ++j) {
					const double p = P(idx[j], m);
					const MatrixXd &Ai = Ainv[j];
					const VectorXd e = X.row(idx[j]).transpose() - mu;
					R += p * Ai * (e * e.transpose() - C[idx[j]]) * Ai;
					// (A^-1 E_cd A^-1)_ab for the basis E_cd (c <= d) of symmetric matrices.
					for (int c = 0; c < d; ++c)
						for (int dd = c; dd < d; ++dd) {
							const int col = vechIndex(c, dd, d);
							for (int a = 0; a < d; ++a)
								for (int b = a; b < d; ++b) {
									double v = Ai(a, c) * Ai(dd, b);
									if (c != dd)
										v += Ai(a, dd) * Ai(c, b);
									Mlin(vechIndex(a, b, d), col) += p * v;
								}
						}
				}
				VectorXd r(nv);
				for (int a = 0; a < d; ++a)
					for (int b = a; b < d; ++b)
						r[vechIndex(a, b, d)] = R(a, b);
				const VectorXd s = Mlin.partialPivLu().solve(r);
				for (int a = 0; a < d; ++a)
					for (int b = a; b < d; ++b)
						S(a, b) = S(b, a) = s[vechIndex(a, b, d)];
				// Sigma_m + C_n must stay a covariance; eq. (4) can give an
				// indefinite solution when the C_n dominate the spread.
				S = clampEigen(S, reg);
			}
		}
		if (C.empty()) {
			// Floor as in the C_n path: keeps tiny components from collapsing
			// onto a handful of points (their likelihood would grow without bound).
			S.diagonal().array() += reg;
		}
		out.means.row(kk) = mu.transpose();
		out.covs[kk] = S;
	}
	mix = std::move(out);
	return loglik;
}

Mixture initialMixture(const MatrixXd &X, int k, uint64_t seed)
{
	const Eigen::Index n = X.rows();
	const int d = static_cast<int>(X.cols());
	k = static_cast<int>(std::min<Eigen::Index>(k, n));
	std::mt19937_64 rng(seed);
	Mixture mix;
	mix.means.resize(k, d);
	VectorXd dist = VectorXd::Constant(n, std::numeric_limits<double>::infinity());
	Eigen::Index first = std::uniform_int_distribution<Eigen::Index>(0, n - 1)(rng);
	mix.means.row(0) = X.row(first);
	for (int m = 1; m < k; ++m) {
		dist = dist.cwiseMin((X.rowwise() - mix.means.row(m - 1)).rowwise().squaredNorm());
		std::discrete_distribution<Eigen::Index> pick(dist.data(), dist.data() + n);
		mix.means.row(m) = X.row(pick(rng));
	}
	const double var = dataScale(X) / 10.0;
	mix.covs.assign(k, var * MatrixXd::Identity(d, d));
	mix.weights = VectorXd::Constant(k, 1.0 / k);
	return mix;
}

ClusterResult fitMixture(const MatrixXd &X, const std::vector<MatrixXd> &C, const ClusterOptions &o)
{
	if (!C.empty() && static_cast<Eigen::Index>(C.size()) != X.rows())
		throw std::invalid_argument("fitMixture: one covariance per point expected");
	const double n = static_cast<double>(X.rows());
	const int d = static_cast<int>(X.cols());
	const double nPar = d + 0.5 * d * (d + 1);
	Mixture mix = initialMixture(X, o.maxComponents, o.seed);
	ClusterResult best;
	best.messageLength = std::numeric_limits<double>::infinity();
	int total = 0;
	// Message length of Figueiredo & Jain (eq. (15)). Their asymptotic term
	// log(n alpha_m / 12) turns negative for components with fewer than 12
	// points, which would make tiny components *shorten* the message; it is
	// floored at 0 (a parameter cannot cost negative bits).
	auto mml = [&](const Mixture &m, double loglik) {
		double s = 0;
		for (int i = 0; i < m.size(); ++i)
			s += std::max(0.0, std::log(n * m.weights[i] / 12.0));
		const double k = m.size();
		return 0.5 * nPar * s + 0.5 * k * std::log(n / 12.0) + 0.5 * k * (nPar + 1) - loglik;
	};
	bool first = true;
	while (true) {
		double prev = std::numeric_limits<double>::infinity();
		double loglik = 0, cost = 0;
		const int iterations = first ? o.maxIterations : std::min(o.maxIterations, o.descentIterations);
		first = false;
		for (int it = 0; it < iterations; ++it) {
			loglik = emIteration(X, C, mix, o);
			++total;
			cost = o.annihilate ? mml(mix, loglik) : -loglik;
			if (std::abs(prev - cost) <= o.tolerance * std::abs(cost))
				break;
			prev = cost;
		}
		// The loglik above belongs to the parameters before the last M-step;
		// evaluate the final ones for the record.
		{
			MatrixXd P = componentLogDensities(X, C, mix);
			P.array().rowwise() += mix.weights.transpose().array().log();
			const VectorXd mx = P.rowwise().maxCoeff();
			loglik = (mx.array() + (P.colwise() - mx).array().exp().rowwise().sum().log()).sum();
			cost = o.annihilate ? mml(mix, loglik) : -loglik;
		}
		best.lengthByComponents.emplace_back(mix.size(), cost);
		if (cost < best.messageLength) {
			best.messageLength = cost;
			best.logLikelihood = loglik;
			best.mixture = mix;
		}
		if (!o.annihilate || mix.size() <= o.minComponents)
			break;
		// Annihilate the least probable component and continue.
		Eigen::Index worst;
		mix.weights.minCoeff(&worst);
		Mixture next;
		const int k = mix.size() - 1;
		next.weights.resize(k);
		next.means.resize(k, d);
		for (int i = 0, j = 0; i <= k; ++i) {
			if (i == worst)
				continue;
			next.weights[j] = mix.weights[i];
			next.means.row(j) = mix.means.row(i);
			next.covs.push_back(mix.covs[i]);
			++j;
		}
		next.weights /= next.weights.sum();
		mix = std::move(next);
	}
	best.iterations = total;
	return best;
}

std::vector<int> assignLabels(const MatrixXd &X, const std::vector<MatrixXd> &C, const Mixture &mix)
{
	MatrixXd P = componentLogDensities(X, C, mix);
	P.array().rowwise() += mix.weights.transpose().array().log();
	std::vector<int> labels(X.rows());
	for (Eigen::Index i = 0; i < X.rows(); ++i) {
		Eigen::Index m;
		P.row(i).maxCoeff(&m);
		labels[i] = static_cast<int>(m);
	}
	return labels;
}

} // namespace pirouette::learn
