// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/vlmm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

namespace pirouette::learn {

namespace {

struct Context {
	std::vector<double> counts; // weighted next-symbol counts
	double total = 0;           // n(s)
	int types = 0;              // T(s): distinct next symbols
	std::vector<double> p;      // smoothed P(. | s)
};

using Contexts = std::map<Sequence, Context>;

Sequence suffixOf(Sequence s) // drop the oldest symbol
{
	s.erase(s.begin());
	return s;
}

Contexts countContexts(const std::vector<Sequence> &seqs, int K, int L, double weight)
{
	Contexts c;
	for (const Sequence &s : seqs)
		for (size_t t = 0; t < s.size(); ++t) {
			if (s[t] < 0 || s[t] >= K)
				throw std::invalid_argument("VLMM: symbol out of range");
			for (int k = 0; k <= L && static_cast<size_t>(k) <= t; ++k) {
				Context &x = c[Sequence(s.begin() + static_cast<long>(t) - k,
							s.begin() + static_cast<long>(t))];
				if (x.counts.empty())
					x.counts.assign(K, 0.0);
				x.types += x.counts[s[t]] == 0;
				x.counts[s[t]] += weight;
				x.total += weight;
			}
		}
	return c;
}

// Interpolated Witten-Bell down the suffix chain, then the uniform floor
// (vlmm.h). Shorter contexts first so that every suffix is done before the
// contexts that back off to it; every suffix of a counted context is counted.
// The floor is applied to the backed-off distribution of the parent as well,
// so the result is a mixture of the uniform distribution at every order.
void smooth(Contexts &c, int K, double floor)
{
	std::vector<Contexts::iterator> order;
	for (auto it = c.begin(); it != c.end(); ++it)
		order.push_back(it);
	std::stable_sort(order.begin(), order.end(),
			 [](const auto &a, const auto &b) { return a->first.size() < b->first.size(); });
	const std::vector<double> uniform(K, 1.0 / K);
	for (const auto &it : order) {
		Context &x = it->second;
		const std::vector<double> &parent = it->first.empty() ? uniform : c.at(suffixOf(it->first)).p;
		x.p.resize(K);
		for (int k = 0; k < K; ++k)
			x.p[k] = (1 - floor) * (x.counts[k] + x.types * parent[k]) / (x.total + x.types) + floor / K;
	}
}

// Growth: every context up to L that is frequent enough and whose
// next-symbol distribution differs enough (weighted KL, Galata et al. 2001)
// from the one of its suffix is added, together with its suffixes (suffix
// closure). Order-1 contexts are always kept.
std::set<Sequence> growTree(const Contexts &c, int K, const VlmmOptions &o)
{
	const double total = c.at({}).total;
	std::set<Sequence> tree{ {} };
	for (const auto &[ctx, x] : c) {
		if (ctx.empty() || static_cast<int>(ctx.size()) > o.maxMemory)
			continue;
		const double prob = x.total / total;
		if (ctx.size() > 1 && prob < o.minContextProb)
			continue;
		bool add = ctx.size() == 1;
		if (!add) {
			const std::vector<double> &ps = c.at(suffixOf(ctx)).p;
			double kl = 0;
			for (int k = 0; k < K; ++k)
				kl += x.p[k] * std::log(x.p[k] / ps[k]);
			add = prob * kl > o.minGain;
		}
		if (add)
			for (Sequence s = ctx; !s.empty(); s = suffixOf(s))
				tree.insert(s);
	}
	return tree;
}

Pfsa buildPfsa(const std::set<Sequence> &tree, const Contexts &counts, int K)
{
	// Prefix closure (Ron et al.): for t = t' k, t' must be a state so that the
	// automaton never forgets a context it still needs. Added prefixes predict
	// like their longest suffix in the grown tree.
	std::set<Sequence> nodes = tree;
	std::map<Sequence, Sequence> predictor;
	for (const Sequence &s : tree)
		predictor[s] = s;
	bool changed = true;
	while (changed) {
		changed = false;
		for (const Sequence &t : std::vector<Sequence>(nodes.begin(), nodes.end())) {
			if (t.size() < 2)
				continue;
			Sequence p = t;
			p.pop_back();
			for (Sequence x = p; !x.empty(); x = suffixOf(x))
				if (!nodes.count(x)) {
					nodes.insert(x);
					Sequence y = x;
					while (!tree.count(y))
						y = suffixOf(y);
					predictor[x] = y;
					changed = true;
				}
		}
	}
	Pfsa m;
	m.numSymbols = K;
	std::map<Sequence, int> index;
	m.contexts.push_back({});
	index[{}] = 0;
	for (const Sequence &s : nodes)
		if (!s.empty()) {
			index[s] = static_cast<int>(m.contexts.size());
			m.contexts.push_back(s);
		}
	const int Q = m.numStates();
	m.transition.resize(Q, K);
	m.output.resize(Q, K);
	for (int q = 0; q < Q; ++q) {
		const std::vector<double> &p = counts.at(predictor.at(m.contexts[q])).p;
		for (int k = 0; k < K; ++k) {
			m.output(q, k) = p[k];
			Sequence next = m.contexts[q];
			next.push_back(k);
			while (!index.count(next)) // longest suffix of q k that is a state
				next = suffixOf(next);
			m.transition(q, k) = index.at(next);
		}
	}
	m.initial = Eigen::VectorXd::Zero(Q);
	return m;
}

// s: how often each state is occupied when running over the training data.
void setInitial(Pfsa &m, const std::vector<Sequence> &train)
{
	double total = 0;
	for (const Sequence &s : train) {
		int q = 0;
		for (int k : s) {
			q = m.transition(q, k);
			m.initial[q] += 1;
			total += 1;
		}
	}
	if (total > 0)
		m.initial /= total;
	else
		m.initial[0] = 1;
}

Pfsa learn(const std::vector<Sequence> &train, int K, const VlmmOptions &o)
{
	Contexts counts = countContexts(train, K, o.maxMemory, o.countWeight);
	if (!counts.count({}))
		throw std::invalid_argument("VLMM: no training symbols");
	smooth(counts, K, o.smoothing);
	Pfsa m = buildPfsa(growTree(counts, K, o), counts, K);
	setInitial(m, train);
	return m;
}

double symbols(const std::vector<Sequence> &seqs)
{
	double n = 0;
	for (const Sequence &s : seqs)
		n += static_cast<double>(s.size());
	return n;
}

// The sequences of the blocks with keep[b] set, one per maximal run of kept
// blocks in every offset of every clip, trimmed by guard frames where the run
// borders a block that is not kept.
std::vector<Sequence> blockSequences(const std::vector<ClipLabels> &clips, const std::vector<bool> &keep, int guard)
{
	const size_t F = keep.size();
	std::vector<Sequence> out;
	for (const ClipLabels &clip : clips)
		for (const Sequence &s : clip) {
			const size_t T = s.size();
			for (size_t f = 0; f < F;) {
				if (!keep[f]) {
					++f;
					continue;
				}
				size_t g = f;
				while (g < F && keep[g])
					++g;
				size_t lo = T * f / F, hi = T * g / F;
				if (f > 0)
					lo += static_cast<size_t>(guard);
				if (g < F)
					hi -= std::min(hi, static_cast<size_t>(guard));
				if (hi > lo)
					out.emplace_back(s.begin() + static_cast<long>(lo),
							 s.begin() + static_cast<long>(hi));
				f = g;
			}
		}
	return out;
}

// Held-out bits of every (smoothing, minGain) pair of the grid, VLMM and
// first order, summed over the folds other than `exclude` (-1: none) with
// `exclude` never used for training either.
struct GridBits {
	std::vector<std::vector<double>> vlmm; // [smoothing][minGain]
	std::vector<double> fomm;              // [smoothing]
	double symbols = 0;
};

GridBits gridBits(const std::vector<ClipLabels> &clips, int K, const VlmmOptions &base, const VlmmSelection &sel,
		  int exclude)
{
	GridBits r;
	r.vlmm.assign(sel.smoothings.size(), std::vector<double>(sel.minGains.size(), 0.0));
	r.fomm.assign(sel.smoothings.size(), 0.0);
	for (int g = 0; g < sel.folds; ++g) {
		if (g == exclude)
			continue;
		std::vector<bool> keep(static_cast<size_t>(sel.folds), true), test(keep.size(), false);
		keep[static_cast<size_t>(g)] = false;
		test[static_cast<size_t>(g)] = true;
		if (exclude >= 0)
			keep[static_cast<size_t>(exclude)] = false;
		const std::vector<Sequence> tr = blockSequences(clips, keep, sel.guard),
					    te = blockSequences(clips, test, 0);
		Contexts counts = countContexts(tr, K, base.maxMemory, base.countWeight);
		if (!counts.count({}))
			continue;
		r.symbols += symbols(te);
		for (size_t i = 0; i < sel.smoothings.size(); ++i) {
			smooth(counts, K, sel.smoothings[i]);
			VlmmOptions o = base;
			o.maxMemory = 1;
			r.fomm[i] += buildPfsa(growTree(counts, K, o), counts, K).bits(te);
			o.maxMemory = base.maxMemory;
			for (size_t j = 0; j < sel.minGains.size(); ++j) {
				o.minGain = sel.minGains[j];
				r.vlmm[i][j] += buildPfsa(growTree(counts, K, o), counts, K).bits(te);
			}
		}
	}
	return r;
}

// The grid point with the fewest held-out bits (first on ties: the grids
// are given from the smallest value up).
void choose(const GridBits &b, const VlmmSelection &sel, VlmmOptions &vlmm, VlmmOptions &fomm)
{
	double bestV = std::numeric_limits<double>::infinity(), bestF = bestV;
	for (size_t i = 0; i < sel.smoothings.size(); ++i) {
		if (b.fomm[i] < bestF) {
			bestF = b.fomm[i];
			fomm.smoothing = sel.smoothings[i];
		}
		for (size_t j = 0; j < sel.minGains.size(); ++j)
			if (b.vlmm[i][j] < bestV) {
				bestV = b.vlmm[i][j];
				vlmm.smoothing = sel.smoothings[i];
				vlmm.minGain = sel.minGains[j];
			}
	}
}

} // namespace

int Pfsa::maxContextLength() const
{
	size_t l = 0;
	for (const Sequence &c : contexts)
		l = std::max(l, c.size());
	return static_cast<int>(l);
}

double Pfsa::bits(const std::vector<Sequence> &seqs) const
{
	double b = 0;
	for (const Sequence &s : seqs) {
		int q = 0;
		for (int k : s) {
			b -= std::log2(output(q, k));
			q = transition(q, k);
		}
	}
	return b;
}

double Pfsa::logLoss(const std::vector<Sequence> &seqs) const
{
	const double n = symbols(seqs);
	return n > 0 ? bits(seqs) / n : 0.0;
}

Pfsa learnVlmm(const std::vector<Sequence> &train, int K, const VlmmOptions &o) { return learn(train, K, o); }

Pfsa learnFirstOrder(const std::vector<Sequence> &train, int K, const VlmmOptions &o)
{
	VlmmOptions first = o;
	first.maxMemory = 1;
	return learn(train, K, first);
}

VlmmEvaluation evaluateVlmm(const std::vector<ClipLabels> &clips, int K, const VlmmOptions &base,
			    const VlmmSelection &sel)
{
	if (sel.folds < 2 || sel.smoothings.empty() || sel.minGains.empty())
		throw std::invalid_argument("VLMM evaluation: need >= 2 folds and non-empty grids");
	VlmmEvaluation r;
	double n = 0;
	for (int f = 0; f < sel.folds; ++f) {
		VlmmOptions v = base, fo = base;
		choose(gridBits(clips, K, base, sel, f), sel, v, fo);
		std::vector<bool> keep(static_cast<size_t>(sel.folds), true), test(keep.size(), false);
		keep[static_cast<size_t>(f)] = false;
		test[static_cast<size_t>(f)] = true;
		const std::vector<Sequence> tr = blockSequences(clips, keep, sel.guard),
					    te = blockSequences(clips, test, 0);
		r.vlmmBits += learnVlmm(tr, K, v).bits(te);
		r.fommBits += learnFirstOrder(tr, K, fo).bits(te);
		n += symbols(te);
	}
	r.vlmmBits /= n;
	r.fommBits /= n;
	r.heldoutSymbols = static_cast<int>(n);
	r.vlmm = base;
	r.fomm = base;
	choose(gridBits(clips, K, base, sel, -1), sel, r.vlmm, r.fomm);
	return r;
}

} // namespace pirouette::learn
