// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/cluster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "parallel.h"

namespace pirouette::learn {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// 2q with q <= 8 (config limit): per-pair work in stack buffers, no heap.
constexpr int kMaxDim = 16;

// Lower Cholesky factor of a symmetric positive-definite d x d matrix
// (column-major, lower triangle read), in place. False unless positive definite.
bool choleskyInPlace(double *a, int d)
{
	for (int j = 0; j < d; ++j) {
		double s = a[j + d * j];
		for (int k = 0; k < j; ++k)
			s -= a[j + d * k] * a[j + d * k];
		if (!(s > 0))
			return false;
		const double l = std::sqrt(s);
		a[j + d * j] = l;
		const double inv = 1.0 / l;
		for (int i = j + 1; i < d; ++i) {
			double t = a[i + d * j];
			for (int k = 0; k < j; ++k)
				t -= a[i + d * k] * a[j + d * k];
			a[i + d * j] = t * inv;
		}
	}
	return true;
}

// log N(e; 0, S) with S given by its lower Cholesky factor L (column-major).
double logGaussChol(const double *L, const double *e, int d)
{
	double z[kMaxDim];
	double quad = 0, prodDiag = 1;
	for (int i = 0; i < d; ++i) {
		double t = e[i];
		for (int k = 0; k < i; ++k)
			t -= L[i + d * k] * z[k];
		z[i] = t / L[i + d * i];
		quad += z[i] * z[i];
		prodDiag *= L[i + d * i];
	}
	return -0.5 * (quad + 2.0 * std::log(prodDiag) + d * std::log(2.0 * M_PI));
}

// Inverse of S from its lower Cholesky factor L: S^-1 = L^-T L^-1 (column-major d x d into out).
void choleskyInverse(const double *L, int d, double *out)
{
	double li[kMaxDim * kMaxDim] = {}; // L^-1, lower
	for (int j = 0; j < d; ++j) {
		li[j + d * j] = 1.0 / L[j + d * j];
		for (int i = j + 1; i < d; ++i) {
			double t = 0;
			for (int k = j; k < i; ++k)
				t -= L[i + d * k] * li[k + d * j];
			li[i + d * j] = t / L[i + d * i];
		}
	}
	for (int j = 0; j < d; ++j)
		for (int i = j; i < d; ++i) {
			double t = 0;
			for (int k = i; k < d; ++k)
				t += li[k + d * i] * li[k + d * j];
			out[i + d * j] = out[j + d * i] = t;
		}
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

// One component's M-step with uncertain points: eq. (3) for the mean and
// eq. (4) solved exactly for Sigma, alternated `covIterations` times.
void uncertainMStep(const MatrixXd &X, const std::vector<MatrixXd> &C, const VectorXd &p,
		    const std::vector<Eigen::Index> &idx, const ClusterOptions &o, double reg, VectorXd &mu,
		    MatrixXd &S)
{
	const int d = static_cast<int>(X.cols());
	const int nv = d * (d + 1) / 2;
	const Eigen::Index np = static_cast<Eigen::Index>(idx.size());
	// Column j: (Sigma + C_n)^-1 of point idx[j] (d x d, column-major).
	MatrixXd Ainv(d * d, np);
	// Column j: sqrt(P) vech((Sigma + C_n)^-1): the eq. (4) operator is then one
	// rank-np update (below) instead of np Kronecker-like products.
	MatrixXd scaled(nv, np);
	for (int it = 0; it < o.covIterations; ++it) {
		for (Eigen::Index j = 0; j < np; ++j) {
			double a[kMaxDim * kMaxDim];
			Eigen::Map<MatrixXd>(a, d, d) = S + C[static_cast<size_t>(idx[j])];
			if (!choleskyInPlace(a, d))
				throw std::runtime_error("cluster: Sigma + C_n not positive definite");
			choleskyInverse(a, d, Ainv.col(j).data());
		}
		// eq. (3)
		MatrixXd lhs = MatrixXd::Zero(d, d);
		VectorXd rhs = VectorXd::Zero(d);
		for (Eigen::Index j = 0; j < np; ++j) {
			const Eigen::Map<const MatrixXd> Ai(Ainv.col(j).data(), d, d);
			lhs += p[j] * Ai;
			rhs.noalias() += p[j] * (Ai * X.row(idx[j]).transpose());
		}
		mu = lhs.ldlt().solve(rhs);
		// eq. (4) as a linear system in the d(d+1)/2 free entries of Sigma:
		// sum_n P A^-1 Sigma A^-1 = sum_n P A^-1 ((x - mu)(x - mu)^T - C_n) A^-1.
		// (A^-1 E_cd A^-1)_ab = A_ac A_db + A_ad A_cb for the symmetric basis
		// E_cd, and G = sum_n P vech(A) vech(A)^T holds every sum_n P A_ij A_kl.
		// Right side without a d^3 product per point: A C_n A = A (A^-1 - Sigma) A
		// = A - A Sigma A, so sum_n P A (e e^T - C_n) A
		// = sum_n P (A e)(A e)^T - sum_n P A + Op(Sigma), where sum_n P A is
		// eq. (3)'s lhs and Op(Sigma) = Mlin vech(Sigma) (same A, same Sigma).
		MatrixXd R = -lhs;
		using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDim, 1>;
		for (Eigen::Index j = 0; j < np; ++j) {
			const Eigen::Map<const MatrixXd> Ai(Ainv.col(j).data(), d, d);
			const SmallVec e = X.row(idx[j]).transpose() - mu;
			const SmallVec ae = Ai * e;
			R.noalias() += p[j] * (ae * ae.transpose());
			const double sp = std::sqrt(p[j]);
			for (int b = 0; b < d; ++b)
				for (int a = b; a < d; ++a)
					scaled(vechIndex(b, a, d), j) = sp * Ai(a, b);
		}
		MatrixXd G = MatrixXd::Zero(nv, nv);
		G.selfadjointView<Eigen::Lower>().rankUpdate(scaled);
		G.triangularView<Eigen::StrictlyUpper>() = G.transpose();
		// sum_n P A_ij A_kl for any index pairs (A symmetric).
		auto g = [&](int i, int j, int kk, int l) {
			return G(vechIndex(i, j, d), vechIndex(kk, l, d));
		};
		MatrixXd Mlin(nv, nv);
		for (int c = 0; c < d; ++c)
			for (int dd = c; dd < d; ++dd) {
				const int col = vechIndex(c, dd, d);
				for (int a = 0; a < d; ++a)
					for (int b = a; b < d; ++b) {
						double v = g(a, c, dd, b);
						if (c != dd)
							v += g(a, dd, c, b);
						Mlin(vechIndex(a, b, d), col) = v;
					}
			}
		VectorXd r(nv), vechS(nv);
		for (int a = 0; a < d; ++a)
			for (int b = a; b < d; ++b) {
				r[vechIndex(a, b, d)] = R(a, b);
				vechS[vechIndex(a, b, d)] = S(a, b);
			}
		r.noalias() += Mlin * vechS;
		const VectorXd s = Mlin.partialPivLu().solve(r);
		for (int a = 0; a < d; ++a)
			for (int b = a; b < d; ++b)
				S(a, b) = S(b, a) = s[vechIndex(a, b, d)];
		// Sigma_m + C_n must stay a covariance; eq. (4) can give an
		// indefinite solution when the C_n dominate the spread.
		S = clampEigen(S, reg);
	}
}

} // namespace

MatrixXd componentLogDensities(const MatrixXd &X, const std::vector<MatrixXd> &C, const Mixture &mix, int threads)
{
	const Eigen::Index n = X.rows();
	const int d = static_cast<int>(X.cols());
	const int k = mix.size();
	if (d > kMaxDim)
		throw std::invalid_argument("cluster: dimension above " + std::to_string(kMaxDim));
	MatrixXd lp(n, k);
	if (C.empty()) {
		for (int m = 0; m < k; ++m) {
			const Eigen::LLT<MatrixXd> L(mix.covs[m]);
			const double logdet = 2.0 * L.matrixLLT().diagonal().array().log().sum();
			const MatrixXd diff = (X.rowwise() - mix.means.row(m)).transpose();
			const MatrixXd z = L.matrixL().solve(diff);
			lp.col(m) = -0.5 * (z.colwise().squaredNorm().array() + logdet +
					    static_cast<double>(X.cols()) * std::log(2.0 * M_PI));
		}
		return lp;
	}
	// N x K small Cholesky factorisations of Sigma_m + C_n: the E-step's whole
	// cost, in stack buffers, split over threads by point. (Skipping pairs by
	// an upper bound on the density was tried: on the dance config the C_n are
	// wide enough that 96 % of the pairs had to be evaluated anyway.)
	parallelRanges(n, threads, [&](Eigen::Index begin, Eigen::Index end) {
		double a[kMaxDim * kMaxDim], e[kMaxDim];
		for (Eigen::Index i = begin; i < end; ++i) {
			const MatrixXd &Ci = C[static_cast<size_t>(i)];
			for (int m = 0; m < k; ++m) {
				const MatrixXd &S = mix.covs[m];
				for (int c = 0; c < d; ++c) {
					e[c] = X(i, c) - mix.means(m, c);
					for (int r = c; r < d; ++r)
						a[r + d * c] = S(r, c) + Ci(r, c);
				}
				lp(i, m) = choleskyInPlace(a, d) ? logGaussChol(a, e, d)
								 : -std::numeric_limits<double>::infinity();
			}
		}
	});
	return lp;
}

double emIteration(const MatrixXd &X, const std::vector<MatrixXd> &C, Mixture &mix, const ClusterOptions &o)
{
	const Eigen::Index n = X.rows();
	const int d = static_cast<int>(X.cols());
	const int k = mix.size();
	// E-step
	MatrixXd P = componentLogDensities(X, C, mix, o.threads);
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
	Mixture out;
	std::vector<int> keep;
	for (int m = 0; m < k; ++m)
		if (w[m] > 0)
			keep.push_back(m);
	const int kk = static_cast<int>(keep.size());
	out.weights.resize(kk);
	out.means.resize(kk, d);
	out.covs.resize(keep.size());
	parallelItems(kk, C.empty() ? 1 : o.threads, [&](int j) {
		const int m = keep[static_cast<size_t>(j)];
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
			// Floor as in the C_n path: keeps tiny components from collapsing
			// onto a handful of points (their likelihood would grow without bound).
			S.diagonal().array() += reg;
		} else {
			VectorXd p(static_cast<Eigen::Index>(idx.size()));
			for (size_t i = 0; i < idx.size(); ++i)
				p[static_cast<Eigen::Index>(i)] = P(idx[i], m);
			uncertainMStep(X, C, p, idx, o, reg, mu, S);
		}
		out.weights[j] = w[m];
		out.means.row(j) = mu.transpose();
		out.covs[static_cast<size_t>(j)] = S;
	});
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

ClusterResult fitMixture(const MatrixXd &X, const std::vector<MatrixXd> &C, const ClusterOptions &o,
			 const ClusterProgress &progress)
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
		int runIterations = 0;
		for (int it = 0; it < iterations; ++it) {
			loglik = emIteration(X, C, mix, o);
			++runIterations;
			++total;
			cost = o.annihilate ? mml(mix, loglik) : -loglik;
			if (std::abs(prev - cost) <= o.tolerance * std::abs(cost))
				break;
			prev = cost;
		}
		// The loglik above belongs to the parameters before the last M-step;
		// evaluate the final ones for the record.
		{
			MatrixXd P = componentLogDensities(X, C, mix, o.threads);
			P.array().rowwise() += mix.weights.transpose().array().log();
			const VectorXd mx = P.rowwise().maxCoeff();
			loglik = (mx.array() + (P.colwise() - mx).array().exp().rowwise().sum().log()).sum();
			cost = o.annihilate ? mml(mix, loglik) : -loglik;
		}
		best.lengthByComponents.emplace_back(mix.size(), cost);
		if (progress)
			progress(mix.size(), runIterations, cost);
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

std::vector<int> assignLabels(const MatrixXd &X, const std::vector<MatrixXd> &C, const Mixture &mix, int threads)
{
	MatrixXd P = componentLogDensities(X, C, mix, threads);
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
