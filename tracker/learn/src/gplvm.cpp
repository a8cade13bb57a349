// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/gplvm.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#ifdef PIROUETTE_LEARN_OPENMP
#include <omp.h>
#endif

#include "pirouette/learn/lbfgs.h"

namespace pirouette::learn {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Explicit OpenBLAS calls for the products of the DTC objective: its kernels
// are picked at run time for the CPU (AVX2/AVX-512 with FMA), while the tree
// is built for generic x86-64 (SSE2), which is all Eigen's inline kernels can
// use. Only these calls go to BLAS; EIGEN_USE_BLAS is not defined (it would
// have to be defined in every translation unit of a binary). docs/learning.md.
CBLAS_TRANSPOSE blasTrans(bool t) { return t ? CblasTrans : CblasNoTrans; }

blasint blasInt(Eigen::Index i) { return static_cast<blasint>(i); }

// C = alpha op(A) op(B) + beta C; with beta == 0, C is (re)sized and need not be set.
void gemm(double alpha, const MatrixXd &A, bool ta, const MatrixXd &B, bool tb, double beta, MatrixXd &C)
{
	const Eigen::Index m = ta ? A.cols() : A.rows(), n = tb ? B.rows() : B.cols();
	const Eigen::Index kk = ta ? A.rows() : A.cols();
	if (beta == 0.0)
		C.resize(m, n);
	cblas_dgemm(CblasColMajor, blasTrans(ta), blasTrans(tb), blasInt(m), blasInt(n), blasInt(kk), alpha, A.data(),
		    blasInt(A.rows()), B.data(), blasInt(B.rows()), beta, C.data(), blasInt(C.rows()));
}

// C = alpha A A^T (trans = false) or alpha A^T A, both triangles filled.
void syrk(double alpha, const MatrixXd &A, bool trans, MatrixXd &C)
{
	const Eigen::Index n = trans ? A.cols() : A.rows(), kk = trans ? A.rows() : A.cols();
	C.resize(n, n);
	cblas_dsyrk(CblasColMajor, CblasLower, blasTrans(trans), blasInt(n), blasInt(kk), alpha, A.data(),
		    blasInt(A.rows()), 0.0, C.data(), blasInt(n));
	C.triangularView<Eigen::StrictlyUpper>() = C.transpose();
}

// B = L^-1 B (trans = false) or L^-T B, L the lower triangle of Lm.
void trsmLower(const MatrixXd &Lm, bool trans, MatrixXd &B)
{
	cblas_dtrsm(CblasColMajor, CblasLeft, CblasLower, blasTrans(trans), CblasNonUnit, blasInt(B.rows()),
		    blasInt(B.cols()), 1.0, Lm.data(), blasInt(Lm.rows()), B.data(), blasInt(B.rows()));
}

// B = B L^-1, L the lower triangle of Lm.
void trsmRightLower(const MatrixXd &Lm, MatrixXd &B)
{
	cblas_dtrsm(CblasColMajor, CblasRight, CblasLower, CblasNoTrans, CblasNonUnit, blasInt(B.rows()),
		    blasInt(B.cols()), 1.0, Lm.data(), blasInt(Lm.rows()), B.data(), blasInt(B.rows()));
}

// B = B L^-T, L the lower triangle of Lm.
void trsmRightLowerTrans(const MatrixXd &Lm, MatrixXd &B)
{
	cblas_dtrsm(CblasColMajor, CblasRight, CblasLower, CblasTrans, CblasNonUnit, blasInt(B.rows()),
		    blasInt(B.cols()), 1.0, Lm.data(), blasInt(Lm.rows()), B.data(), blasInt(B.rows()));
}

template<typename A, typename B>
void squaredDistancesInto(const A &a, const B &b, MatrixXd &r)
{
	r.noalias() = (-2.0 * a) * b.transpose();
	r.colwise() += a.rowwise().squaredNorm();
	r.rowwise() += b.rowwise().squaredNorm().transpose();
	r = r.cwiseMax(0.0);
}

// LAPACK from the same OpenBLAS (its own blocked potrf/trtri/lauum); the
// trailing arguments are the Fortran lengths of the character arguments.
extern "C" {
void dpotrf_(const char *uplo, const blasint *n, double *a, const blasint *lda, blasint *info, size_t);
void dtrtri_(const char *uplo, const char *diag, const blasint *n, double *a, const blasint *lda, blasint *info, size_t,
	     size_t);
void dlauum_(const char *uplo, const blasint *n, double *a, const blasint *lda, blasint *info, size_t);
}

// A = L L^T in place, L lower with the strict upper triangle zeroed; false
// when A is not (numerically) positive definite.
bool potrfLower(MatrixXd &A)
{
	const blasint n = blasInt(A.rows());
	blasint info = 0;
	dpotrf_("L", &n, A.data(), &n, &info, 1);
	A.triangularView<Eigen::StrictlyUpper>().setZero();
	return info == 0;
}

// L^-1 in place for a lower triangular L (strict upper triangle zero, stays zero).
void trtriLower(MatrixXd &A)
{
	const blasint n = blasInt(A.rows());
	blasint info = 0;
	dtrtri_("L", "N", &n, A.data(), &n, &info, 1, 1);
}

// L^T L in place for a lower triangular L, both triangles filled.
void lauumLower(MatrixXd &A)
{
	const blasint n = blasInt(A.rows());
	blasint info = 0;
	dlauum_("L", &n, A.data(), &n, &info, 1);
	A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
}

} // namespace

MatrixXd squaredDistances(const MatrixXd &a, const MatrixXd &b)
{
	MatrixXd r;
	squaredDistancesInto(a, b, r);
	return r;
}

MatrixXd rbf(const MatrixXd &a, const MatrixXd &b, double gamma)
{
	return (squaredDistances(a, b) * (-0.5 * gamma)).array().exp().matrix();
}

DtcObjective::DtcObjective(const MatrixXd &Y, const MatrixXd *Kbc, int latentDim, int numInducing, double jitter)
	: Y_(Y), Kbc_(Kbc), n_(Y.rows()), d_(Y.cols()), q_(latentDim), m_(numInducing), jitter_(jitter)
{
}

VectorXd DtcObjective::pack(const MatrixXd &free, const MatrixXd &U, const KernelParams &k) const
{
	VectorXd t(size());
	t.head(n_ * q_) = Eigen::Map<const VectorXd>(free.data(), n_ * q_);
	t.segment(n_ * q_, m_ * q_) = Eigen::Map<const VectorXd>(U.data(), m_ * q_);
	t.tail(4) << std::log(k.alpha), std::log(k.gamma), std::log(k.bias), std::log(k.beta);
	return t;
}

void DtcObjective::unpack(const VectorXd &t, MatrixXd &free, MatrixXd &U, KernelParams &k) const
{
	free = Eigen::Map<const MatrixXd>(t.data(), n_, q_);
	U = Eigen::Map<const MatrixXd>(t.data() + n_ * q_, m_, q_);
	const auto h = t.tail(4);
	k = { std::exp(h[0]), std::exp(h[1]), std::exp(h[2]), std::exp(h[3]) };
}

MatrixXd DtcObjective::latent(const VectorXd &t) const
{
	const Eigen::Map<const MatrixXd> free(t.data(), n_, q_);
	return Kbc_ ? MatrixXd(*Kbc_ * free) : MatrixXd(free);
}

double DtcObjective::evaluate(const VectorXd &theta, VectorXd *grad) const
{
	constexpr double kInf = std::numeric_limits<double>::infinity();
	Workspace &w = ws_;
	const Eigen::Map<const MatrixXd> free(theta.data(), n_, q_);
	const Eigen::Map<const MatrixXd> U(theta.data() + n_ * q_, m_, q_);
	const auto lk = theta.tail(4);
	const KernelParams k{ std::exp(lk[0]), std::exp(lk[1]), std::exp(lk[2]), std::exp(lk[3]) };
	if (Kbc_)
		gemm(1.0, *Kbc_, false, free, false, 0.0, w.X);
	else
		w.X = free;
	const MatrixXd &X = w.X;
	const double N = static_cast<double>(n_), D = static_cast<double>(d_), M = static_cast<double>(m_);
	const double s2 = 1.0 / k.beta;

	// Everything is kept M x N (K_mn and its gradient) so the elementwise
	// products run over contiguous columns.
	squaredDistancesInto(U, X, w.R2mn);
	w.KrMn = (w.R2mn * (-0.5 * k.gamma)).array().exp() * k.alpha;
	squaredDistancesInto(U, U, w.R2mm);
	w.KrMm = (w.R2mm * (-0.5 * k.gamma)).array().exp() * k.alpha;
	w.Kmn = w.KrMn.array() + k.bias;
	const MatrixXd &Kmn = w.Kmn;

	// L L^T = K_mm + jitter I with the jitter relative to the kernel's
	// amplitude, grown tenfold while the Cholesky fails.
	double jitter = jitter_ * (k.alpha + k.bias);
	bool factored = false;
	for (int attempt = 0; attempt < kJitterGrowths; ++attempt, jitter *= 10.0) {
		w.Kmm = w.KrMm.array() + k.bias;
		w.Kmm.diagonal().array() += jitter;
		w.L = w.Kmm;
		factored = potrfLower(w.L);
		if (factored) {
			lastJitter_ = jitter;
			break;
		}
	}
	if (!factored)
		return kInf;

	// Stable DTC algebra (the form of Titsias 2009 / GPy's VarDTC): only
	// V = L^-1 K_mn and B = I + beta V V^T are formed. B's eigenvalues are
	// >= 1 however close two pseudo-inputs come; K_mm^-1 and
	// (K_mm + beta Phi)^-1 are never formed, so their condition number does
	// not enter the objective. Sigma = I/beta + V^T V,
	// Sigma^-1 = beta I - beta^2 V^T B^-1 V.
	w.V = Kmn;
	trsmLower(w.L, false, w.V);
	syrk(k.beta, w.V, false, w.B);
	w.B.diagonal().array() += 1.0;
	w.LB = w.B;
	if (!potrfLower(w.LB))
		return kInf;
	gemm(1.0, w.V, false, Y_, false, 0.0, w.C); // V Y, M x D
	trsmLower(w.LB, false, w.C);
	trsmLower(w.LB, true, w.C); // C = B^-1 V Y
	// W = Sigma^-1 Y formed explicitly: the closed forms of tr(Y^T W) in
	// M x D algebra cancel catastrophically when beta is large.
	w.W = Y_;
	gemm(-k.beta * k.beta, w.V, true, w.C, false, k.beta, w.W);
	const double logdetB = 2.0 * w.LB.diagonal().array().log().sum();

	// eq. (1): D/2 ln|Sigma| + 1/2 tr(Sigma^-1 Y Y^T) + 1/2 sum |x|^2 + const,
	// ln|Sigma| = N ln(1/beta) + ln|B| (matrix determinant lemma).
	const double f = 0.5 * D * (N * std::log(s2) + logdetB) + 0.5 * Y_.cwiseProduct(w.W).sum() +
			 0.5 * N * D * std::log(2.0 * M_PI) + 0.5 * X.squaredNorm();
	if (!grad)
		return f;

	// With G = D Sigma^-1 - W W^T (N x N, never formed):
	//   dL/dK_mn = K_mm^-1 K_mn G = L^-T (V G),
	//   dL/dK_mm = -1/2 L^-T (V G V^T) L^-1,
	// and, since V Sigma^-1 = beta B^-1 V and V W = beta C,
	//   V G = beta (D B^-1 V - C W^T),  V G V^T = D (I - B^-1) - beta^2 C C^T.
	w.Binv = w.LB;
	trtriLower(w.Binv);
	lauumLower(w.Binv);                                      // B^-1 = LB^-T LB^-1
	gemm(D * k.beta, w.Binv, false, w.V, false, 0.0, w.GnT); // M x N
	gemm(-k.beta, w.C, false, w.W, true, 1.0, w.GnT);
	trsmLower(w.L, true, w.GnT); // dL/dK_mn
	syrk(0.5 * k.beta * k.beta, w.C, false, w.Gm);
	w.Gm -= (0.5 * D) * (MatrixXd::Identity(m_, m_) - w.Binv);
	trsmLower(w.L, true, w.Gm);
	trsmRightLower(w.L, w.Gm); // dL/dK_mm
	w.Gm = 0.5 * (w.Gm + w.Gm.transpose()).eval();
	// tr(Sigma^-1) = beta (N - M + tr(B^-1))
	const double trG = D * k.beta * (N - M + w.Binv.trace()) - w.W.squaredNorm();

	grad->resize(size());
	VectorXd &g = *grad;
	auto h = g.tail(4);
	// The jitter is proportional to alpha + bias, so it carries a share of
	// their derivatives through tr(dL/dK_mm).
	const double jitterShare = jitter * w.Gm.trace() / (k.alpha + k.bias);
	h[2] = k.bias * (w.GnT.sum() + w.Gm.sum() + jitterShare);
	h[3] = -0.5 * s2 * trG;
	// From here on GnT holds T = GnT o K^rbf_mn and Gm holds S = Gm o K^rbf_mm.
	MatrixXd &T = w.GnT, &S = w.Gm;
	T.array() *= w.KrMn.array();
	S.array() *= w.KrMm.array();
	h[0] = T.sum() + S.sum() + k.alpha * jitterShare;
	h[1] = -0.5 * k.gamma * (T.cwiseProduct(w.R2mn).sum() + S.cwiseProduct(w.R2mm).sum());

	// d k_rbf(x_i, u_j) / d x_i = -gamma k_rbf (x_i - u_j)
	w.dX.noalias() = T.transpose() * U;
	w.dX -= T.colwise().sum().transpose().asDiagonal() * X;
	w.dX *= k.gamma;
	w.dX += X;
	w.dU.noalias() = T * X - T.rowwise().sum().asDiagonal() * U;
	w.dU.noalias() += 2.0 * (S * U - S.rowwise().sum().asDiagonal() * U);
	w.dU *= k.gamma;
	Eigen::Map<MatrixXd> gFree(g.data(), n_, q_);
	if (Kbc_) {
		gemm(1.0, *Kbc_, true, w.dX, false, 0.0, w.gA);
		gFree = w.gA;
	} else {
		gFree = w.dX;
	}
	Eigen::Map<MatrixXd>(g.data() + n_ * q_, m_, q_) = w.dU;
	return f;
}

FullGpObjective::FullGpObjective(const MatrixXd &Y, const MatrixXd *Kbc, int latentDim, double jitter)
	: Y_(Y), Kbc_(Kbc), n_(Y.rows()), d_(Y.cols()), q_(latentDim), jitter_(jitter)
{
}

double FullGpObjective::evaluate(const VectorXd &theta, VectorXd *grad) const
{
	constexpr double kInf = std::numeric_limits<double>::infinity();
	Workspace &w = ws_;
	const Eigen::Map<const MatrixXd> free(theta.data(), n_, q_);
	const auto lk = theta.tail(4);
	const KernelParams k{ std::exp(lk[0]), std::exp(lk[1]), std::exp(lk[2]), std::exp(lk[3]) };
	if (Kbc_)
		gemm(1.0, *Kbc_, false, free, false, 0.0, w.X);
	else
		w.X = free;
	const MatrixXd &X = w.X;
	const Eigen::Index n = n_;
	const double N = static_cast<double>(n_), D = static_cast<double>(d_);
	const double s2 = 1.0 / k.beta;
	// Every N x N matrix is symmetric and only its lower triangle is
	// computed and read (LAPACK/BLAS with uplo = L): half the exponentials
	// and elementwise passes, no transposed copies.
	squaredDistancesInto(X, X, w.R2);
	// eq. (2): K = alpha k_rbf + bias + I/beta (+ a jitter relative to alpha + bias).
	const double jitter = jitter_ * (k.alpha + k.bias);
	w.Kr.resize(n, n);
	w.L.resize(n, n);
	for (Eigen::Index c = 0; c < n; ++c) {
		const Eigen::Index len = n - c;
		w.Kr.col(c).tail(len) = (w.R2.col(c).tail(len) * (-0.5 * k.gamma)).array().exp() * k.alpha;
		w.L.col(c).tail(len) = w.Kr.col(c).tail(len).array() + k.bias;
	}
	w.L.diagonal().array() += s2 + jitter;
	const blasint nb = blasInt(n);
	blasint info = 0;
	dpotrf_("L", &nb, w.L.data(), &nb, &info, 1);
	if (info != 0)
		return kInf;
	const double logdetK = 2.0 * w.L.diagonal().array().log().sum();
	// K^-1 (lower triangle) from the factor: L^-1, then L^-T L^-1.
	w.Kinv = w.L;
	dtrtri_("L", "N", &nb, w.Kinv.data(), &nb, &info, 1, 1);
	dlauum_("L", &nb, w.Kinv.data(), &nb, &info, 1);
	w.Alpha.resize(n, d_); // K^-1 Y
	cblas_dsymm(CblasColMajor, CblasLeft, CblasLower, nb, blasInt(d_), 1.0, w.Kinv.data(), nb, Y_.data(), nb, 0.0,
		    w.Alpha.data(), nb);
	// eq. (1): D/2 ln|K| + 1/2 tr(K^-1 Y Y^T) + ND/2 ln 2 pi + 1/2 sum |x|^2.
	const double f = 0.5 * D * logdetK + 0.5 * Y_.cwiseProduct(w.Alpha).sum() + 0.5 * N * D * std::log(2.0 * M_PI) +
			 0.5 * X.squaredNorm();
	if (!grad)
		return f;
	// G = dL/dK = 1/2 (D K^-1 - K^-1 Y Y^T K^-1) (lower triangle), then in
	// one pass over it: sum G, tr G, T = G o alpha k_rbf (stored in G), sum T,
	// sum T o R2 and the row sums of the symmetric T.
	w.G.resize(n, n);
	cblas_dsyrk(CblasColMajor, CblasLower, CblasNoTrans, nb, blasInt(d_), -0.5, w.Alpha.data(), nb, 0.0, w.G.data(),
		    nb);
	w.rowT.setZero(n);
	double sumG = 0, sumT = 0, sumTR2 = 0, trG = 0;
	for (Eigen::Index c = 0; c < n; ++c) {
		double *g = w.G.col(c).data();
		const double *kinv = w.Kinv.col(c).data(), *kr = w.Kr.col(c).data(), *r2 = w.R2.col(c).data();
		const double gd = g[c] + 0.5 * D * kinv[c];
		trG += gd;
		sumG += gd;
		const double td = gd * kr[c];
		g[c] = td;
		sumT += td;
		sumTR2 += td * r2[c];
		double colT = td, cG = 0, cT = 0, cTR2 = 0;
		for (Eigen::Index r = c + 1; r < n; ++r) {
			const double gv = g[r] + 0.5 * D * kinv[r];
			const double t = gv * kr[r];
			g[r] = t;
			cG += gv;
			cT += t;
			cTR2 += t * r2[r];
			w.rowT[r] += t;
		}
		colT += cT;
		w.rowT[c] += colT;
		sumG += 2.0 * cG;
		sumT += 2.0 * cT;
		sumTR2 += 2.0 * cTR2;
	}
	grad->resize(size());
	VectorXd &gv = *grad;
	auto h = gv.tail(4);
	h[2] = k.bias * (sumG + trG * jitter_);
	h[3] = -s2 * trG;
	h[0] = sumT + k.alpha * jitter_ * trG;
	h[1] = -0.5 * k.gamma * sumTR2;
	// dL/dx_i = sum_j 2 T_ij (-gamma)(x_i - x_j) + x_i (T symmetric).
	w.dX.resize(n, q_);
	cblas_dsymm(CblasColMajor, CblasLeft, CblasLower, nb, blasInt(q_), 2.0 * k.gamma, w.G.data(), nb, X.data(), nb,
		    0.0, w.dX.data(), nb);
	w.dX -= (2.0 * k.gamma) * (w.rowT.asDiagonal() * X);
	w.dX += X;
	Eigen::Map<MatrixXd> gFree(gv.data(), n_, q_);
	if (Kbc_) {
		gemm(1.0, *Kbc_, true, w.dX, false, 0.0, w.gA);
		gFree = w.gA;
	} else {
		gFree = w.dX;
	}
	return f;
}

void GplvmModel::computePredictor(double jitter)
{
	const Eigen::Index m = U.rows();
	MatrixXd Kmm = (rbf(U, U, kernel.gamma) * kernel.alpha).array() + kernel.bias;
	Kmm.diagonal().array() += jitter;
	const MatrixXd Kmn = ((rbf(X, U, kernel.gamma) * kernel.alpha).array() + kernel.bias).matrix().transpose();
	const Eigen::LLT<MatrixXd> L(Kmm);
	const MatrixXd V = L.matrixL().solve(Kmn);
	MatrixXd B = MatrixXd::Identity(m, m) + kernel.beta * V * V.transpose();
	const Eigen::LLT<MatrixXd> LB(B);
	// mean = k A^-1 K_mn Y, A^-1 = beta L^-T B^-1 L^-1 (DTC predictive mean)
	meanWeights = kernel.beta * L.matrixU().solve(LB.solve(V * Y));
	// var = k** - k (K_mm^-1 - A^-1/beta) k^T = k** - k L^-T (I - B^-1) L^-1 k^T
	const MatrixXd Linv = L.matrixL().solve(MatrixXd::Identity(m, m));
	const MatrixXd inner = MatrixXd::Identity(m, m) - LB.solve(MatrixXd::Identity(m, m));
	varWeights = Linv.transpose() * inner * Linv;
	varWeights = 0.5 * (varWeights + varWeights.transpose()).eval();
}

void GplvmModel::predict(const VectorXd &x, VectorXd &mean, double &var) const
{
	const MatrixXd xs = x.transpose();
	const VectorXd kx = ((rbf(xs, U, kernel.gamma) * kernel.alpha).array() + kernel.bias).transpose();
	mean = outMean + outScale.cwiseProduct(meanWeights.transpose() * kx);
	var = std::max(0.0, kernel.alpha + kernel.bias - kx.dot(varWeights * kx));
}

MatrixXd GplvmModel::predictMean(const MatrixXd &Xs) const
{
	const MatrixXd K = (rbf(Xs, U, kernel.gamma) * kernel.alpha).array() + kernel.bias;
	MatrixXd m = K * meanWeights;
	m.array().rowwise() *= outScale.transpose().array();
	m.rowwise() += outMean.transpose();
	return m;
}

VectorXd GplvmModel::predictVariance(const MatrixXd &Xs) const
{
	const MatrixXd K = (rbf(Xs, U, kernel.gamma) * kernel.alpha).array() + kernel.bias;
	const VectorXd quad = (K * varWeights).cwiseProduct(K).rowwise().sum();
	return (kernel.alpha + kernel.bias - quad.array()).cwiseMax(0.0);
}

MatrixXd GplvmModel::backMap(const MatrixXd &Yraw) const
{
	MatrixXd ys = Yraw.rowwise() - outMean.transpose();
	ys.array().rowwise() /= outScale.transpose().array();
	if (bcGamma <= 0)
		throw std::logic_error("backMap: model is not back-constrained");
	return rbf(ys, Y, bcGamma) * bcWeights;
}

double GplvmModel::latentResidual(const VectorXd &ys, const VectorXd &x, VectorXd *grad) const
{
	const MatrixXd xs = x.transpose();
	const VectorXd kr = (rbf(xs, U, kernel.gamma) * kernel.alpha).transpose();
	const VectorXd k = kr.array() + kernel.bias;
	const VectorXd r = meanWeights.transpose() * k - ys;
	if (grad) {
		// d k_j / dx = -gamma kr_j (x - u_j)
		const VectorXd w = (meanWeights * r).cwiseProduct(kr);
		*grad = -kernel.gamma * (w.sum() * x - U.transpose() * w);
	}
	return 0.5 * r.squaredNorm();
}

VectorXd GplvmModel::fitLatent(const VectorXd &yRaw, const VectorXd &x0, int maxIterations, int nearestStarts) const
{
	const VectorXd ys = (yRaw - outMean).cwiseQuotient(outScale);
	auto f = [&](const VectorXd &x, VectorXd &g) {
		return latentResidual(ys, x, &g);
	};
	// Starts: x0 (usually the back-mapping) and the latent points of the
	// training outputs nearest to y; the best local optimum wins.
	std::vector<VectorXd> starts{ x0 };
	if (nearestStarts > 0 && X.rows() == Y.rows()) {
		const VectorXd dist = (Y.rowwise() - ys.transpose()).rowwise().squaredNorm();
		std::vector<Eigen::Index> order(static_cast<size_t>(dist.size()));
		std::iota(order.begin(), order.end(), Eigen::Index{ 0 });
		const size_t n = std::min(order.size(), static_cast<size_t>(nearestStarts));
		std::partial_sort(order.begin(), order.begin() + static_cast<long>(n), order.end(),
				  [&](Eigen::Index a, Eigen::Index b) { return dist[a] < dist[b]; });
		for (size_t i = 0; i < n; ++i)
			starts.push_back(X.row(order[i]).transpose());
	}
	LbfgsOptions o;
	o.maxIterations = maxIterations;
	o.gradTolerance = 1e-9;
	VectorXd best = x0;
	double bestF = std::numeric_limits<double>::infinity();
	for (VectorXd x : starts) {
		minimizeLbfgs(f, x, o);
		const double fx = latentResidual(ys, x, nullptr);
		if (fx < bestF) {
			bestF = fx;
			best = x;
		}
	}
	return best;
}

namespace {

double medianSquaredDistance(const MatrixXd &Y)
{
	// Subsample for large N: the median of ~250k pairs is plenty.
	const Eigen::Index n = Y.rows();
	const Eigen::Index step = std::max<Eigen::Index>(1, n / 500);
	std::vector<double> d;
	for (Eigen::Index i = 0; i < n; i += step)
		for (Eigen::Index j = i + step; j < n; j += step)
			d.push_back((Y.row(i) - Y.row(j)).squaredNorm());
	if (d.empty())
		return 1.0;
	std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
	return std::max(d[d.size() / 2], 1e-12);
}

// Lloyd's k-means from the given centres (deterministic); an empty cluster keeps its centre.
MatrixXd kMeans(const MatrixXd &X, MatrixXd C, int iterations)
{
	std::vector<Eigen::Index> label(static_cast<size_t>(X.rows()));
	for (int it = 0; it < iterations; ++it) {
		const MatrixXd d2 = squaredDistances(X, C);
		for (Eigen::Index i = 0; i < X.rows(); ++i)
			d2.row(i).minCoeff(&label[static_cast<size_t>(i)]);
		MatrixXd sum = MatrixXd::Zero(C.rows(), C.cols());
		VectorXd count = VectorXd::Zero(C.rows());
		for (Eigen::Index i = 0; i < X.rows(); ++i) {
			sum.row(label[static_cast<size_t>(i)]) += X.row(i);
			count[label[static_cast<size_t>(i)]] += 1;
		}
		for (Eigen::Index j = 0; j < C.rows(); ++j)
			if (count[j] > 0)
				C.row(j) = sum.row(j) / count[j];
	}
	return C;
}

} // namespace

GplvmModel trainGplvm(const MatrixXd &Yraw, const GplvmOptions &opt, const GplvmProgress &progress)
{
	const Eigen::Index n = Yraw.rows(), d = Yraw.cols();
	const int q = opt.latentDim, m = opt.numInducing;
	if (q < 1 || q >= d)
		throw std::invalid_argument("latent dimension must be in [1, D)");
	if (m < 1 || m > n)
		throw std::invalid_argument("number of pseudo-inputs must be in [1, N]");
#ifdef PIROUETTE_LEARN_OPENMP
	if (opt.threads > 0) {
		omp_set_num_threads(opt.threads);
		Eigen::setNbThreads(opt.threads);
	}
#endif
	GplvmModel model;
	model.q = q;
	model.outMean = Yraw.colwise().mean().transpose();
	MatrixXd Yc = Yraw.rowwise() - model.outMean.transpose();
	const VectorXd sd = (Yc.colwise().squaredNorm() / std::max<double>(1, n - 1)).cwiseSqrt().transpose();
	if (opt.scaling == OutputScaling::Global) {
		const double s = std::sqrt(sd.squaredNorm() / d);
		model.outScale = VectorXd::Constant(d, s > 0 ? s : 1.0);
	} else {
		const double floor = 1e-3 * std::max(1e-12, sd.maxCoeff());
		model.outScale = sd.cwiseMax(floor);
	}
	Yc.array().rowwise() /= model.outScale.transpose().array();
	model.Y = Yc;

	// PCA initialisation, each latent dimension scaled to unit variance.
	Eigen::SelfAdjointEigenSolver<MatrixXd> es(Yc.transpose() * Yc);
	MatrixXd X0 = Yc * es.eigenvectors().rightCols(q).rowwise().reverse();
	for (int j = 0; j < q; ++j) {
		const double s = std::sqrt(X0.col(j).squaredNorm() / std::max<double>(1, n - 1));
		if (s > 0)
			X0.col(j) /= s;
	}

	MatrixXd Kbc;
	MatrixXd free = X0;
	// Preconditioned back-constraint: with L L^T = K_bc + ridge I the free
	// parameters are Z = L^T A, so X = K_bc A = P Z with P = K_bc L^-T. The
	// model is the same (A = L^-T Z); only the optimiser's metric changes:
	// the Hessian in A is K_bc H_X K_bc, in Z about L^T H_X L, the square
	// root of the condition number. Kbc below then holds P, which the
	// objectives use as they use K_bc (X = P free, gradient P^T dX).
	MatrixXd bcL;
	if (opt.backConstrained) {
		model.bcGamma = opt.bcGamma > 0 ? opt.bcGamma : opt.bcGammaScale / medianSquaredDistance(Yc);
		Kbc = rbf(Yc, Yc, model.bcGamma);
		// A such that Kbc A ~ X0 (ridge-regularised).
		bcL = Kbc;
		bcL.diagonal().array() += opt.bcRidge;
		if (!potrfLower(bcL))
			throw std::runtime_error("back-constraint kernel not positive definite (raise bcRidge)");
		free = X0;
		trsmLower(bcL, false, free); // L^-1 X0
		if (opt.bcPrecondition) {
			trsmRightLowerTrans(bcL, Kbc); // P = K_bc L^-T
		} else {
			trsmLower(bcL, true, free); // A = (K_bc + ridge I)^-1 X0
			bcL.resize(0, 0);
		}
	}
	// A from the free parameters (identity unless preconditioned).
	auto bcWeightsOf = [&](const MatrixXd &f) {
		if (bcL.size() == 0)
			return f;
		MatrixXd a = f;
		trsmLower(bcL, true, a);
		return a;
	};
	// Pseudo-inputs: k-means centres of the initial latent points, started
	// from evenly spaced training points (the rows are time-ordered, so these
	// spread along the trajectories). The centres follow the density of the
	// latent points; on CMU 01_01 this lowered the held-out least-squares RMSE
	// from 1.37 to 1.34 deg (docs/learning.md, "GPy side-by-side").
	MatrixXd U(m, q);
	const MatrixXd Xinit = opt.backConstrained ? MatrixXd(Kbc * free) : X0;
	for (int j = 0; j < m; ++j)
		U.row(j) = Xinit.row(static_cast<Eigen::Index>((static_cast<double>(j) + 0.5) * n / m));
	U = kMeans(Xinit, U, 20);

	const DtcObjective obj(model.Y, opt.backConstrained ? &Kbc : nullptr, q, m, opt.jitter);
	VectorXd theta = obj.pack(free, U, opt.initKernel);
	// L-BFGS in rounds: a round ends early when two pseudo-inputs collapse
	// (gamma |u_i - u_j|^2 < kCollapse, their kernel columns equal to 5
	// digits, so K_mm is singular but for the jitter and the pair carries one
	// pseudo-input's worth of information). The later one of each such pair
	// is re-seeded at the training latent point the pseudo-inputs cover
	// least (smallest max_j k(x_i, u_j)) and L-BFGS restarts with an empty
	// memory; the iteration budget is shared by all rounds.
	constexpr double kCollapse = 1e-4;
	constexpr int kMaxReseedRounds = 20;
	const Eigen::Index nq = n * q;
	auto collapsedPairs = [&](const VectorXd &t) {
		const Eigen::Map<const MatrixXd> Ut(t.data() + nq, m, q);
		const double gamma = std::exp(t[t.size() - 3]);
		std::vector<std::pair<int, int>> pairs;
		const MatrixXd d2 = squaredDistances(Ut, Ut);
		std::vector<bool> taken(static_cast<size_t>(m), false);
		for (int j = 1; j < m; ++j)
			for (int i = 0; i < j; ++i)
				if (!taken[static_cast<size_t>(i)] && gamma * d2(i, j) < kCollapse) {
					pairs.emplace_back(i, j);
					taken[static_cast<size_t>(j)] = true;
					break;
				}
		return pairs;
	};
	LbfgsOptions lo;
	lo.gradTolerance = opt.gradTolerance;
	lo.relTolerance = opt.relTolerance;
	auto fn = [&](const VectorXd &t, VectorXd &g) {
		return obj.evaluate(t, &g);
	};
	int itDone = 0;
	bool collapsed = false;
	auto cb = [&](int it, double f, const VectorXd &t) {
		model.objectiveTrace.push_back(f);
		if (progress)
			progress(itDone + it, f);
		if (it % 10 == 0 && !collapsedPairs(t).empty()) {
			collapsed = true;
			return false;
		}
		return true;
	};
	LbfgsResult r;
	// maxIterations == 0: no DTC phase (the exact GP from the start when
	// the polish runs).
	r.stopReason = "no DTC iterations";
	for (int round = 0; opt.maxIterations > 0; ++round) {
		lo.maxIterations = opt.maxIterations - itDone;
		lo.maxEvaluations = std::max(1, 4 * opt.maxIterations - model.evaluations);
		collapsed = false;
		r = minimizeLbfgs(fn, theta, lo, cb);
		itDone += r.iterations;
		model.evaluations += r.evaluations;
		model.restarts += r.restarts;
		if (!collapsed || round == kMaxReseedRounds || itDone >= opt.maxIterations)
			break;
		const MatrixXd Xnow = obj.latent(theta);
		Eigen::Map<MatrixXd> Ut(theta.data() + nq, m, q);
		const double gamma = std::exp(theta[theta.size() - 3]);
		for (const auto &pr : collapsedPairs(theta)) {
			const VectorXd cover =
				(squaredDistances(Xnow, Ut) * (-0.5 * gamma)).array().exp().rowwise().maxCoeff();
			Eigen::Index worst = 0;
			cover.minCoeff(&worst);
			Ut.row(pr.second) = Xnow.row(worst);
			++model.reseeds;
		}
	}
	model.iterations = itDone;
	model.stopReason = collapsed ? "pseudo-inputs kept collapsing" : r.stopReason;
	model.gradInfNorm = r.gradInfNorm;

	obj.unpack(theta, free, model.U, model.kernel);
	if (n <= opt.fullGpMaxN && opt.polishIterations > 0) {
		// Full-GP polish: the exact eq. (1) from the DTC solution, then the
		// exact GP predictor (U = X, M = N).
		const FullGpObjective full(model.Y, opt.backConstrained ? &Kbc : nullptr, q, opt.jitter);
		VectorXd tf(full.size());
		tf.head(nq) = theta.head(nq);
		tf.tail(4) = theta.tail(4);
		LbfgsOptions po;
		po.gradTolerance = opt.gradTolerance;
		po.relTolerance = opt.relTolerance;
		po.maxIterations = opt.polishIterations;
		auto ffn = [&](const VectorXd &t, VectorXd &g) {
			return full.evaluate(t, &g);
		};
		auto fcb = [&](int it, double f, const VectorXd &) {
			model.objectiveTrace.push_back(f);
			if (progress)
				progress(itDone + it, f);
			return true;
		};
		const LbfgsResult pr = minimizeLbfgs(ffn, tf, po, fcb);
		model.polishIterations = pr.iterations;
		model.evaluations += pr.evaluations;
		model.restarts += pr.restarts;
		model.stopReason =
			(opt.maxIterations > 0 ? r.stopReason + "; full-GP polish: " : "full GP: ") + pr.stopReason;
		model.gradInfNorm = pr.gradInfNorm;
		model.fullGp = true;
		free = Eigen::Map<const MatrixXd>(tf.data(), n, q);
		const auto h = tf.tail(4);
		model.kernel = { std::exp(h[0]), std::exp(h[1]), std::exp(h[2]), std::exp(h[3]) };
		model.X = opt.backConstrained ? MatrixXd(Kbc * free) : free;
		if (opt.backConstrained)
			model.bcWeights = bcWeightsOf(free);
		model.U = model.X;
		model.jitter = opt.jitter * (model.kernel.alpha + model.kernel.bias);
		// Exact GP predictor: mean = k(x, X) K^-1 Y, var = k** - k K^-1 k^T
		// with K = K_rbf + bias + (1/beta + jitter) I.
		MatrixXd K =
			(rbf(model.X, model.X, model.kernel.gamma) * model.kernel.alpha).array() + model.kernel.bias;
		K.diagonal().array() += 1.0 / model.kernel.beta + model.jitter;
		const Eigen::LLT<MatrixXd> L(K);
		model.meanWeights = L.solve(model.Y);
		model.varWeights = L.solve(MatrixXd::Identity(n, n));
		return model;
	}
	model.X = obj.latent(theta);
	if (opt.backConstrained)
		model.bcWeights = bcWeightsOf(free);
	// The predictor uses the jitter the objective used at the optimum.
	obj.evaluate(theta, nullptr);
	model.jitter = obj.lastJitter();
	model.computePredictor(model.jitter);
	return model;
}

} // namespace pirouette::learn
