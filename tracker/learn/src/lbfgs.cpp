// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/lbfgs.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace pirouette::learn {

namespace {

struct Trial {
	double a = 0;
	double f = 0;
	double d = 0; // directional derivative
};

// Minimiser of the cubic through (a,fa,da), (b,fb,db), kept inside the
// interval shrunk by 10 % at each end; bisection when the cubic has none.
double cubicStep(const Trial &lo, const Trial &hi)
{
	const double a = lo.a, b = hi.a;
	double x = 0.5 * (a + b);
	const double d1 = lo.d + hi.d - 3 * (lo.f - hi.f) / (a - b);
	const double disc = d1 * d1 - lo.d * hi.d;
	if (disc >= 0 && std::isfinite(hi.f)) {
		const double d2 = (b > a ? 1.0 : -1.0) * std::sqrt(disc);
		const double denom = hi.d - lo.d + 2 * d2;
		if (denom != 0)
			x = b - (b - a) * (hi.d + d2 - d1) / denom;
	}
	const double lower = std::min(a, b), upper = std::max(a, b), w = upper - lower;
	if (!std::isfinite(x) || x < lower + 0.1 * w || x > upper - 0.1 * w)
		x = 0.5 * (a + b);
	return x;
}

} // namespace

LbfgsResult minimizeLbfgs(const Objective &fn, Eigen::VectorXd &x, const LbfgsOptions &opt,
			  const IterationCallback &callback)
{
	LbfgsResult res;
	const Eigen::Index n = x.size();
	const int maxEval = opt.maxEvaluations > 0 ? opt.maxEvaluations : 4 * opt.maxIterations;
	Eigen::VectorXd g(n), xt(n), gt(n), p(n);
	double f = fn(x, g);
	res.evaluations = 1;
	if (!std::isfinite(f) || !g.allFinite()) {
		res.f = std::numeric_limits<double>::quiet_NaN();
		res.stopReason = "objective or gradient not finite at the start";
		return res;
	}
	std::deque<Eigen::VectorXd> S, Y;
	std::deque<double> rho;
	bool restarted = false;

	while (true) {
		if (g.lpNorm<Eigen::Infinity>() <= opt.gradTolerance * std::max(1.0, x.lpNorm<Eigen::Infinity>())) {
			res.stopReason = "gradient tolerance";
			break;
		}
		if (res.iterations >= opt.maxIterations) {
			res.stopReason = "max iterations";
			break;
		}
		if (res.evaluations >= maxEval) {
			res.stopReason = "max evaluations";
			break;
		}
		// Two-loop recursion (alg. 7.4).
		p = -g;
		const int m = static_cast<int>(S.size());
		std::vector<double> alpha(m);
		for (int i = m - 1; i >= 0; --i) {
			alpha[i] = rho[i] * S[i].dot(p);
			p -= alpha[i] * Y[i];
		}
		if (m > 0)
			p *= S.back().dot(Y.back()) / Y.back().squaredNorm();
		for (int i = 0; i < m; ++i) {
			const double beta = rho[i] * Y[i].dot(p);
			p += (alpha[i] - beta) * S[i];
		}
		double d0 = g.dot(p);
		bool steepest = m == 0;
		if (!(d0 < 0)) { // not a descent direction: restart from steepest descent
			steepest = true;
			S.clear(), Y.clear(), rho.clear();
			p = -g;
			d0 = g.dot(p);
		}

		// Strong Wolfe line search (alg. 3.5 / 3.6).
		const Trial t0{ 0, f, d0 };
		Trial prev = t0;
		double a = m == 0 ? std::min(1.0, 1.0 / p.lpNorm<Eigen::Infinity>()) : 1.0;
		Trial best = t0;
		Eigen::VectorXd bestG = g;
		auto eval = [&](double step) {
			xt = x + step * p;
			Trial t{ step, fn(xt, gt), 0 };
			++res.evaluations;
			if (!std::isfinite(t.f) || !gt.allFinite())
				t.f = std::numeric_limits<double>::infinity();
			t.d = gt.dot(p);
			if (t.f < best.f) {
				best = t;
				bestG = gt;
			}
			return t;
		};
		auto wolfeOk = [&](const Trial &t) {
			return std::abs(t.d) <= -opt.c2 * d0;
		};
		auto armijoFails = [&](const Trial &t) {
			return t.f > f + opt.c1 * t.a * d0;
		};
		auto zoom = [&](Trial lo, Trial hi) {
			for (int k = 0; k < opt.maxLineSearch && res.evaluations < maxEval; ++k) {
				const Trial t = eval(cubicStep(lo, hi));
				if (armijoFails(t) || t.f >= lo.f) {
					hi = t;
				} else {
					if (wolfeOk(t))
						return true;
					if (t.d * (hi.a - lo.a) >= 0)
						hi = lo;
					lo = t;
				}
				if (std::abs(hi.a - lo.a) < 1e-16 * std::max(1.0, std::abs(lo.a)))
					break;
			}
			return false;
		};
		for (int k = 0; k < opt.maxLineSearch && res.evaluations < maxEval; ++k) {
			const Trial t = eval(a);
			if (armijoFails(t) || (k > 0 && t.f >= prev.f)) {
				zoom(prev, t);
				break;
			}
			if (wolfeOk(t))
				break;
			if (t.d >= 0) {
				zoom(t, prev);
				break;
			}
			prev = t;
			a *= 2;
		}
		// Accept the best sufficient-decrease point even when the curvature
		// condition was not met; the BFGS update is skipped if s'y <= 0. A
		// search without one restarts from the current (best) point with an
		// empty memory, i.e. along steepest descent; when that fails too, f
		// cannot be decreased along -g at this precision and the run stops.
		if (!(best.a > 0) || armijoFails(best)) {
			if (!restarted && !steepest) {
				S.clear(), Y.clear(), rho.clear();
				restarted = true;
				++res.restarts;
				continue;
			}
			res.stopReason = "no decrease along steepest descent";
			break;
		}
		restarted = false;
		Eigen::VectorXd s = best.a * p;
		Eigen::VectorXd yv = bestG - g;
		x += s;
		const double fOld = f;
		f = best.f;
		g = bestG;
		++res.iterations;
		const double sy = s.dot(yv);
		if (sy > 1e-12 * yv.squaredNorm()) {
			S.push_back(std::move(s));
			Y.push_back(std::move(yv));
			rho.push_back(1.0 / sy);
			if (static_cast<int>(S.size()) > opt.memory) {
				S.pop_front(), Y.pop_front(), rho.pop_front();
			}
		}
		if (callback && !callback(res.iterations, f, x)) {
			res.stopReason = "stopped by callback";
			break;
		}
		if (std::abs(fOld - f) <= opt.relTolerance * std::max(1.0, std::abs(f))) {
			res.stopReason = "relative decrease";
			break;
		}
	}
	res.f = f;
	res.gradInfNorm = g.lpNorm<Eigen::Infinity>();
	return res;
}

} // namespace pirouette::learn
