// SPDX-License-Identifier: Apache-2.0
#include "cli/error_budget.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <unordered_map>
#include <vector>

#include <Eigen/Dense>

#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/replay.h"

#include "cli/bench_evidence.h"

namespace pirouette::cli {

bool evidenceFloorMm(const std::string &recording, double &mm, std::string *error)
{
	std::vector<FitFromTruth> fits;
	if (!fitFromTruth(recording, { 0.f }, fits, error))
		return false;
	mm = fits[0].centreErrorMm;
	return true;
}

namespace {

// The GP mean (paper §4.1, kernel of eq. (2)) of the theta outputs, double.
struct ThetaGp {
	const core::GpPredictorView *gp = nullptr;
	int offset = 0, count = 0;
	void eval(const Eigen::VectorXd &x, Eigen::VectorXd &y) const
	{
		const int q = gp->latentDim, m = gp->pseudoCount, d = gp->featureDim;
		y.setZero(count);
		for (int j = 0; j < m; ++j) {
			double r2 = 0;
			for (int a = 0; a < q; ++a) {
				const double t = x[a] - double(gp->pseudoInputs[j * q + a]);
				r2 += t * t;
			}
			const double k = double(gp->alphaRbf) * std::exp(-0.5 * double(gp->gamma) * r2);
			for (int o = 0; o < count; ++o)
				y[o] += k * double(gp->meanWeights[size_t(j) * size_t(d) + size_t(offset + o)]);
		}
		for (int o = 0; o < count; ++o) {
			double bias = 0;
			for (int j = 0; j < m; ++j)
				bias += double(gp->meanWeights[size_t(j) * size_t(d) + size_t(offset + o)]);
			y[o] += double(gp->alphaBias) * bias;
			const double s = gp->outputScale ? double(gp->outputScale[offset + o]) : 1.0;
			const double mu = gp->outputMean ? double(gp->outputMean[offset + o]) : 0.0;
			y[o] = y[o] * s + mu;
		}
	}
};

// Levenberg-Marquardt on |f(x) - target|^2 from x (forward-difference
// Jacobian with step h(a, x_a) for coordinate a): at most `iterations`
// Jacobians, stopping when a step gains less than stopTol * (1 + cost).
// Returns the final cost; x holds its point.
double levenbergMarquardt(const std::function<void(const Eigen::VectorXd &, Eigen::VectorXd &)> &f,
			  const std::function<double(int, double)> &h, const Eigen::VectorXd &target, int iterations,
			  double stopTol, Eigen::VectorXd &x)
{
	const int n = int(x.size());
	Eigen::VectorXd y, y2;
	f(x, y);
	double cost = (y - target).squaredNorm(), lambda = 1e-3;
	Eigen::MatrixXd J(target.size(), n);
	for (int it = 0; it < iterations; ++it) {
		for (int a = 0; a < n; ++a) {
			Eigen::VectorXd xh = x;
			const double step = h(a, x[a]);
			xh[a] += step;
			f(xh, y2);
			J.col(a) = (y2 - y) / step;
		}
		const Eigen::VectorXd r = y - target;
		const Eigen::MatrixXd H = J.transpose() * J;
		const Eigen::VectorXd gr = J.transpose() * r;
		bool improved = false;
		for (int tries = 0; tries < 8 && !improved; ++tries) {
			Eigen::MatrixXd A = H;
			A.diagonal() += lambda * (H.diagonal().array() + 1e-9).matrix();
			const Eigen::VectorXd xn = x + A.ldlt().solve(-gr);
			f(xn, y2);
			const double c = (y2 - target).squaredNorm();
			if (c < cost) {
				improved = true;
				x = xn;
				y = y2;
				const double gain = cost - c;
				cost = c;
				lambda = std::max(1e-7, lambda * 0.3);
				if (gain < stopTol * (1.0 + cost))
					return cost;
			} else
				lambda *= 10.0;
		}
		if (!improved)
			break;
	}
	return cost;
}

// |theta_GP(x) - target|^2 from x0.
double fitLatent(const ThetaGp &g, const Eigen::VectorXd &target, Eigen::VectorXd &x)
{
	return levenbergMarquardt([&](const Eigen::VectorXd &v, Eigen::VectorXd &y) { g.eval(v, y); },
				  [](int, double xa) { return 1e-5 * std::max(1.0, std::abs(xa)); }, target, 40, 1e-10,
				  x);
}

// The 15 joints of latent point x[0..q) posed on `body` at the root
// (rootPos, root), optionally moved by x[q..q+6) (position mm, rotation
// vector rad): 45 values, world mm.
void jointsOf(const ThetaGp &g, const body::BodyModelF &b, const Eigen::Vector3d &rootPos,
	      const Eigen::Quaterniond &root, int q, const Eigen::VectorXd &x, Eigen::VectorXd &out)
{
	Eigen::VectorXd y;
	g.eval(x.head(q), y);
	body::Pose<float> p;
	for (int d = 0; d < g.count; ++d)
		p.theta[size_t(d)] = float(y[d]);
	Eigen::Vector3d pos = rootPos;
	Eigen::Quaterniond rot = root;
	if (x.size() >= q + 6) {
		pos += x.segment<3>(q);
		const Eigen::Vector3d v = x.segment<3>(q + 3);
		if (v.norm() > 1e-12)
			rot = Eigen::Quaterniond(Eigen::AngleAxisd(v.norm(), v.normalized())) * root;
	}
	p.root = rot.cast<float>();
	p.rootPos = pos.cast<float>();
	body::FkResult<float> fk;
	body::forwardKinematics(b, p, fk);
	out.resize(3 * body::kNumEvalJoints);
	for (int j = 0; j < body::kNumEvalJoints; ++j)
		for (int c = 0; c < 3; ++c)
			out[3 * j + c] = double(fk.joints[size_t(j)][c]);
}

// Levenberg-Marquardt on the squared joint distances sum_j |joint_j(x) -
// truth_j|^2 from x: the latent point (and with x of size q + 6 the root)
// whose pose is nearest the truth in the joints' space.
double fitJoints(const ThetaGp &g, const body::BodyModelF &b, const Eigen::Vector3d &rootPos,
		 const Eigen::Quaterniond &root, int q, const Eigen::VectorXd &target, Eigen::VectorXd &x)
{
	return levenbergMarquardt(
		[&](const Eigen::VectorXd &v, Eigen::VectorXd &y) { jointsOf(g, b, rootPos, root, q, v, y); },
		[q](int a, double xa) { return a < q       ? 1e-4 * std::max(1.0, std::abs(xa))
					       : a < q + 3 ? 0.5
							   : 1e-4; },
		target, 30, 1e-8, x);
}

} // namespace

bool modelFloorMm(const std::string &recording, const firmware::TrackerBundle &bundle, double &mm, std::string *error)
{
	ModelFloorBreakdown b;
	if (!modelFloorBreakdown(recording, bundle, nullptr, b, error))
		return false;
	mm = b.freeTracker.meanMm;
	return true;
}

bool modelFloorBreakdown(const std::string &recording, const firmware::TrackerBundle &bundle,
			 const body::BodyModelF *given, ModelFloorBreakdown &out, std::string *error)
{
	out = ModelFloorBreakdown{};
	replay::Recording rec;
	if (Status s = rec.open(recording, error); !s)
		return false;
	std::vector<replay::GroundTruthFrame> gt;
	if (Status s = rec.loadGroundTruth(body::kEvalJointNames, gt, error); !s)
		return false;
	mocap::Retargeted truth;
	try {
		mocap::LoadOptions lo;
		lo.bvhUnitMm = 1.0;
		truth = mocap::retarget(mocap::loadBvh(recording + "/groundtruth.bvh", lo));
	} catch (const std::exception &e) {
		*error = recording + "/groundtruth.bvh: " + e.what();
		return false;
	}
	const body::BodyModelF truthBody = truth.model.cast<float>();
	const core::GpPredictorView &gp = bundle.latent.gp;
	ThetaGp g{ &gp, bundle.latent.layout.thetaOffset, bundle.latent.layout.thetaCount };
	if (g.count != body::kNumDof || gp.latentDim <= 0 || gp.pseudoCount <= 0) {
		*error = "model floor: the model's GP has no joint-angle outputs";
		return false;
	}
	const int q = gp.latentDim;
	std::unordered_map<uint64_t, size_t> byFrame;
	for (size_t i = 0; i < gt.size(); ++i)
		byFrame[gt[i].frame] = i;
	const int bg = rec.backgroundFrames();
	// Sums per row: latent x {tracker, truth, given}, true x {tracker, truth, given}.
	FloorRow *rows[6] = { &out.latentTracker, &out.latentTruth, &out.latentGiven,
			      &out.trueTracker,   &out.trueTruth,   &out.trueGiven };
	const body::BodyModelF *bodies[3] = { &bundle.body, &truthBody, given };
	std::array<std::array<double, body::kNumEvalJoints>, 6> sums{};
	double thetaSq = 0;
	int n = 0;
	Eigen::VectorXd prev;
	FloorRow *jointRows[6] = { &out.jointTracker, &out.jointTruth, &out.jointGiven,
				   &out.freeTracker,  &out.freeTruth,  &out.freeGiven };
	std::array<std::array<double, body::kNumEvalJoints>, 6> jointSums{};
	std::array<Eigen::VectorXd, 3> prevJoint;
	for (size_t k = 0; k < truth.poses.size(); ++k) {
		auto it = byFrame.find(uint64_t(bg) + k);
		if (it == byFrame.end())
			continue;
		const replay::GroundTruthFrame &f = gt[it->second];
		if (std::find(f.present.begin(), f.present.end(), false) != f.present.end())
			continue;
		const body::Pose<double> &p = truth.poses[k];
		Eigen::VectorXd target(g.count);
		for (int d = 0; d < g.count; ++d)
			target[d] = p.theta[size_t(d)];
		// Starts: the three pseudo-inputs whose mean is closest, and the
		// previous frame's optimum.
		std::vector<std::pair<double, int>> order;
		Eigen::VectorXd x(q), y;
		for (int j = 0; j < gp.pseudoCount; ++j) {
			for (int a = 0; a < q; ++a)
				x[a] = gp.pseudoInputs[j * q + a];
			g.eval(x, y);
			order.push_back({ (y - target).squaredNorm(), j });
		}
		std::partial_sort(order.begin(), order.begin() + std::min<ptrdiff_t>(3, ptrdiff_t(order.size())),
				  order.end());
		std::vector<Eigen::VectorXd> starts;
		for (size_t s = 0; s < std::min<size_t>(3, order.size()); ++s) {
			for (int a = 0; a < q; ++a)
				x[a] = gp.pseudoInputs[order[s].second * q + a];
			starts.push_back(x);
		}
		if (prev.size() == q)
			starts.push_back(prev);
		double best = std::numeric_limits<double>::infinity();
		Eigen::VectorXd bestX;
		for (Eigen::VectorXd s : starts) {
			const double c = fitLatent(g, target, s);
			if (c < best) {
				best = c;
				bestX = s;
			}
		}
		prev = bestX;
		g.eval(bestX, y);
		thetaSq += (y - target).squaredNorm() / double(g.count);
		body::Pose<float> poses[2];
		for (int d = 0; d < g.count; ++d) {
			poses[0].theta[size_t(d)] = float(y[d]);
			poses[1].theta[size_t(d)] = float(p.theta[size_t(d)]);
		}
		for (body::Pose<float> &fit : poses) {
			fit.root = p.root.cast<float>();
			fit.rootPos = p.rootPos.cast<float>();
		}
		for (int r = 0; r < 6; ++r) {
			const body::BodyModelF *b = bodies[r % 3];
			if (!b)
				continue;
			body::FkResult<float> fk;
			body::forwardKinematics(*b, poses[r / 3], fk);
			for (int j = 0; j < body::kNumEvalJoints; ++j) {
				Eigen::Vector3d d;
				for (int c = 0; c < 3; ++c)
					d[c] = double(fk.joints[size_t(j)][c]) - f.jointsMm[size_t(j)][size_t(c)];
				sums[size_t(r)][size_t(j)] += d.norm();
			}
		}
		// Joint-space optima on each body, then with the root free.
		Eigen::VectorXd tj(3 * body::kNumEvalJoints);
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			for (int c = 0; c < 3; ++c)
				tj[3 * j + c] = f.jointsMm[size_t(j)][size_t(c)];
		auto addRow = [&](int r, const body::BodyModelF &b, const Eigen::VectorXd &xs) {
			Eigen::VectorXd jp;
			jointsOf(g, b, p.rootPos, p.root, q, xs, jp);
			for (int j = 0; j < body::kNumEvalJoints; ++j)
				jointSums[size_t(r)][size_t(j)] += (jp.segment<3>(3 * j) - tj.segment<3>(3 * j)).norm();
		};
		for (int r = 0; r < 3; ++r) {
			if (!bodies[r])
				continue;
			Eigen::VectorXd a = bestX, bx;
			double c = fitJoints(g, *bodies[r], p.rootPos, p.root, q, tj, a);
			bx = a;
			if (prevJoint[size_t(r)].size() == q) {
				Eigen::VectorXd b2 = prevJoint[size_t(r)];
				if (fitJoints(g, *bodies[r], p.rootPos, p.root, q, tj, b2) < c)
					bx = b2;
			}
			prevJoint[size_t(r)] = bx;
			addRow(r, *bodies[r], bx);
			Eigen::VectorXd fr = Eigen::VectorXd::Zero(q + 6);
			fr.head(q) = bx;
			fitJoints(g, *bodies[r], p.rootPos, p.root, q, tj, fr);
			addRow(3 + r, *bodies[r], fr);
			if (r == 0) {
				out.rootShiftMm += fr.segment<3>(q);
				// World-frame increment v: R' = exp(v) R, in the pelvis frame R^T v.
				out.rootTiltRad += p.root.conjugate() * Eigen::Vector3d(fr.segment<3>(q + 3));
				out.rootAngleRad += fr.segment<3>(q + 3).norm();
			}
		}
		n++;
	}
	if (!n) {
		*error = recording + ": no frames with ground truth for the model floor";
		return false;
	}
	for (int r = 0; r < 6; ++r) {
		if (!bodies[r % 3])
			continue;
		double m = 0;
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			rows[r]->jointMm[size_t(j)] = sums[size_t(r)][size_t(j)] / n;
			m += rows[r]->jointMm[size_t(j)];
		}
		rows[r]->meanMm = m / body::kNumEvalJoints;
	}
	for (int r = 0; r < 6; ++r) {
		if (!bodies[r % 3])
			continue;
		double m = 0;
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			jointRows[r]->jointMm[size_t(j)] = jointSums[size_t(r)][size_t(j)] / n;
			m += jointRows[r]->jointMm[size_t(j)];
		}
		jointRows[r]->meanMm = m / body::kNumEvalJoints;
	}
	out.thetaRmsRad = std::sqrt(thetaSq / n);
	out.rootShiftMm /= n;
	out.rootTiltRad /= n;
	out.rootAngleRad /= n;
	out.frames = n;
	return true;
}

} // namespace pirouette::cli
