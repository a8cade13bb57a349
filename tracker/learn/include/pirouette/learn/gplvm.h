// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace pirouette::learn {

// Kernel of eq. (2): k(x, x') = alpha exp(-gamma/2 |x - x'|^2) + bias + delta/beta.
struct KernelParams {
	double alpha = 1.0;
	double gamma = 1.0;
	double bias = 1e-2;
	double beta = 100.0;
};

// Squared Euclidean distances between the rows of a and b.
Eigen::MatrixXd squaredDistances(const Eigen::MatrixXd &a, const Eigen::MatrixXd &b);
// exp(-gamma/2 |a_i - b_j|^2), no amplitude, no bias (also the back-constraint kernel).
Eigen::MatrixXd rbf(const Eigen::MatrixXd &a, const Eigen::MatrixXd &b, double gamma);

// Negative log likelihood eq. (1) under the DTC sparse approximation
// (Quiñonero-Candela & Rasmussen 2005, sec. 5): Y ~ N(0, Q + I/beta) with
// Q = K_nm K_mm^-1 K_mn over M pseudo-inputs U, plus the prior 1/2 sum |x_i|^2.
// With a back-constraint matrix Kbc (N x N, k_bc(y_i, y_j)) the latent points
// are X = Kbc A and the free parameters are A; without one they are X itself.
//
// Parameter vector layout: [A or X (N*q, column-major) | U (M*q, column-major)
// | log alpha, log gamma, log bias, log beta].
class DtcObjective
{
public:
	DtcObjective(const Eigen::MatrixXd &Y, const Eigen::MatrixXd *Kbc, int latentDim, int numInducing,
		     double jitter = 1e-6);

	int size() const { return static_cast<int>(n_ * q_ + m_ * q_ + 4); }
	int latentDim() const { return q_; }
	int numInducing() const { return m_; }

	// f(theta); gradient when grad != nullptr (resized). The jitter added to
	// K_mm is relative: jitter * (alpha + bias), grown tenfold (up to
	// kJitterGrowths - 1 times) while the Cholesky of K_mm fails; +inf when it
	// still fails (the optimiser then shortens its step). Reuses a workspace
	// of the object: one evaluation at a time per object.
	double evaluate(const Eigen::VectorXd &theta, Eigen::VectorXd *grad) const;
	// The absolute jitter the last successful evaluation added to K_mm.
	double lastJitter() const { return lastJitter_; }
	static constexpr int kJitterGrowths = 7;

	Eigen::VectorXd pack(const Eigen::MatrixXd &free, const Eigen::MatrixXd &U, const KernelParams &k) const;
	void unpack(const Eigen::VectorXd &theta, Eigen::MatrixXd &free, Eigen::MatrixXd &U, KernelParams &k) const;
	// Latent points X for a parameter vector (Kbc A or the free X).
	Eigen::MatrixXd latent(const Eigen::VectorXd &theta) const;

private:
	// The temporaries of evaluate(), kept between calls: the M x N and M x M
	// blocks are larger than malloc's mmap threshold, and allocating them
	// afresh on every call cost more in page faults than the products
	// (perf, M = 150 on CMU 01_01).
	struct Workspace {
		Eigen::MatrixXd X, R2mn, KrMn, Kmn, R2mm, KrMm, Kmm, L, V, B, LB, C, W, Binv;
		Eigen::MatrixXd GnT, Gm, dX, dU, gA;
	};

	const Eigen::MatrixXd &Y_;
	const Eigen::MatrixXd *Kbc_;
	Eigen::Index n_, d_;
	int q_, m_;
	double jitter_;
	mutable double lastJitter_ = 0;
	mutable Workspace ws_;
};

// The exact (dense) eq. (1) with the kernel of eq. (2): K = alpha k_rbf +
// bias + I/beta + jitter (alpha + bias) I, N^3 per evaluation. Used to
// polish a DTC solution when N is small enough (GplvmOptions::fullGpMaxN).
// Parameter layout: [A or X (N*q, column-major) | log alpha, log gamma,
// log bias, log beta].
class FullGpObjective
{
public:
	FullGpObjective(const Eigen::MatrixXd &Y, const Eigen::MatrixXd *Kbc, int latentDim, double jitter = 1e-8);
	int size() const { return static_cast<int>(n_ * q_ + 4); }
	// f(theta), gradient when grad != nullptr; +inf when the Cholesky of K fails.
	double evaluate(const Eigen::VectorXd &theta, Eigen::VectorXd *grad) const;

private:
	struct Workspace {
		Eigen::MatrixXd X, R2, Kr, L, Kinv, Alpha, G, dX, gA;
		Eigen::VectorXd rowT;
	};
	const Eigen::MatrixXd &Y_;
	const Eigen::MatrixXd *Kbc_;
	Eigen::Index n_, d_;
	int q_;
	double jitter_;
	mutable Workspace ws_;
};

enum class OutputScaling { Global, PerDimension };

struct GplvmOptions {
	int latentDim = 3;
	int numInducing = 100;
	bool backConstrained = true;
	// Back-constraint kernel width: gamma_bc = bcGammaScale / median |y_i - y_j|^2
	// (scaled outputs), unless bcGamma > 0 gives it directly.
	double bcGammaScale = 2.0;
	double bcGamma = 0;
	double bcRidge = 1e-3; // A starts at (K_bc + bcRidge I)^-1 X_PCA
	// Optimise Z = L^T A (L L^T = K_bc + bcRidge I) instead of A: the same
	// model, a better-conditioned problem for L-BFGS (trainGplvm).
	bool bcPrecondition = false;
	int maxIterations = 1000;
	double gradTolerance = 1e-6;
	double relTolerance = 1e-12;
	OutputScaling scaling = OutputScaling::Global;
	double jitter = 1e-6; // relative to alpha + bias (DtcObjective::evaluate)
	// After the DTC iterations, when N <= fullGpMaxN: polishIterations of
	// L-BFGS on the exact eq. (1) (FullGpObjective), and the exact GP
	// predictor (U = X). 0 iterations: DTC only.
	int fullGpMaxN = 1000;
	int polishIterations = 0;
	int threads = 0; // 0: leave Eigen/OpenMP default
	KernelParams initKernel{};
};

// A trained model: everything prediction and back-mapping need.
struct GplvmModel {
	int q = 0;
	Eigen::VectorXd outMean;   // D, raw units
	Eigen::VectorXd outScale;  // D, y_scaled = (y - outMean) / outScale
	Eigen::MatrixXd Y;         // N x D scaled training outputs (for g)
	double bcGamma = 0;        // 0 when not back-constrained
	Eigen::MatrixXd bcWeights; // N x q, x = sum_j A_j k_bc(y, y_j)
	Eigen::MatrixXd X;         // N x q training latent points
	Eigen::MatrixXd U;         // M x q pseudo-inputs
	KernelParams kernel;
	Eigen::MatrixXd meanWeights; // M x D: mean(x) = k(x, U) meanWeights (scaled)
	Eigen::MatrixXd varWeights;  // M x M: var(x) = k(x,x) - k(x,U) varWeights k(U,x)
	std::vector<double> objectiveTrace;
	int iterations = 0;
	int evaluations = 0;      // objective + gradient evaluations (line search included)
	int restarts = 0;         // L-BFGS memory restarts after a failed line search
	int reseeds = 0;          // collapsed pseudo-inputs re-seeded (trainGplvm)
	int polishIterations = 0; // full-GP polish iterations (their evaluations are in evaluations)
	bool fullGp = false;      // U = X: the exact GP predictor
	double gradInfNorm = 0;   // |gradient|_inf at the returned parameters
	std::string stopReason;   // LbfgsResult's stop rule (lbfgs.h)

	double jitter = 0; // absolute jitter on K_mm at the optimum (DtcObjective::lastJitter)

	// Recomputes meanWeights and varWeights from X, U, kernel, Y; jitter is
	// absolute (added to the diagonal of K_mm).
	void computePredictor(double jitter);

	// GP mean (raw units) and variance (scaled units, without the noise
	// 1/beta; the per-dimension raw variance is var * outScale^2).
	void predict(const Eigen::VectorXd &x, Eigen::VectorXd &mean, double &var) const;
	Eigen::MatrixXd predictMean(const Eigen::MatrixXd &Xs) const; // raw units, rows
	Eigen::VectorXd predictVariance(const Eigen::MatrixXd &Xs) const;
	// Back-mapping g(y) of raw feature vectors (rows).
	Eigen::MatrixXd backMap(const Eigen::MatrixXd &Yraw) const;
	// 1/2 |mean(x) - ys|^2 for a scaled output ys (the reconstruction error
	// the held-out RMSE measures); gradient in x when grad != nullptr. (The
	// predictive density with the variance term was tried as the criterion:
	// on CMU 01_01 it gave 2.56 deg held-out RMSE against 1.57 deg.)
	double latentResidual(const Eigen::VectorXd &ys, const Eigen::VectorXd &x, Eigen::VectorXd *grad) const;
	// Least-squares latent point (latentResidual), L-BFGS from x0 (usually the
	// back-mapping) and from the latent points of the nearestStarts training
	// outputs closest to y; the best local optimum wins.
	Eigen::VectorXd fitLatent(const Eigen::VectorXd &yRaw, const Eigen::VectorXd &x0, int maxIterations = 200,
				  int nearestStarts = 3) const;
};

using GplvmProgress = std::function<void(int iteration, double objective)>;

// PCA initialisation, then L-BFGS over (A, U, log-hyperparameters).
GplvmModel trainGplvm(const Eigen::MatrixXd &Yraw, const GplvmOptions &options, const GplvmProgress &progress = {});

} // namespace pirouette::learn
