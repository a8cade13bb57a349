// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/vlmm.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace pirouette::learn {

namespace {

using Counts = std::map<Sequence, std::vector<double>>; // context -> next-symbol counts

Counts countContexts(const std::vector<Sequence> &seqs, int K, int L)
{
	Counts c;
	for (const Sequence &s : seqs)
		for (size_t t = 0; t < s.size(); ++t) {
			if (s[t] < 0 || s[t] >= K)
				throw std::invalid_argument("VLMM: symbol out of range");
			for (int k = 0; k <= L && static_cast<size_t>(k) <= t; ++k) {
				Sequence ctx(s.begin() + static_cast<long>(t) - k, s.begin() + static_cast<long>(t));
				auto &v = c[ctx];
				if (v.empty())
					v.assign(K, 0.0);
				v[s[t]] += 1;
			}
		}
	return c;
}

std::vector<double> smoothed(const std::vector<double> &counts, double gammaMin)
{
	double tot = 0;
	for (double v : counts)
		tot += v;
	const double K = static_cast<double>(counts.size());
	std::vector<double> p(counts.size());
	for (size_t i = 0; i < p.size(); ++i)
		p[i] = (1.0 - gammaMin) * (tot > 0 ? counts[i] / tot : 1.0 / K) + gammaMin / K;
	return p;
}

Sequence suffixOf(Sequence s) // drop the oldest symbol
{
	s.erase(s.begin());
	return s;
}

// Longest suffix of ctx that is a node.
const Sequence &longestSuffix(const std::map<Sequence, int> &nodes, Sequence ctx, Sequence &storage)
{
	while (!nodes.count(ctx))
		ctx = suffixOf(ctx);
	storage = ctx;
	return storage;
}

Pfsa buildPfsa(const std::set<Sequence> &tree, const Counts &counts, int K, double gammaMin,
	       const std::vector<Sequence> &train)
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
	Sequence tmp;
	for (int q = 0; q < Q; ++q) {
		const auto it = counts.find(predictor.at(m.contexts[q]));
		const std::vector<double> p =
			smoothed(it != counts.end() ? it->second : std::vector<double>(K, 0.0), gammaMin);
		for (int k = 0; k < K; ++k) {
			m.output(q, k) = p[k];
			Sequence next = m.contexts[q];
			next.push_back(k);
			m.transition(q, k) = index.at(longestSuffix(index, next, tmp));
		}
	}
	// s: how often each state is occupied when running over the training data.
	m.initial = Eigen::VectorXd::Zero(Q);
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
	return m;
}

} // namespace

int Pfsa::maxContextLength() const
{
	size_t l = 0;
	for (const Sequence &c : contexts)
		l = std::max(l, c.size());
	return static_cast<int>(l);
}

double Pfsa::logLoss(const std::vector<Sequence> &seqs) const
{
	double bits = 0, n = 0;
	for (const Sequence &s : seqs) {
		int q = 0;
		for (int k : s) {
			bits -= std::log2(output(q, k));
			n += 1;
			q = transition(q, k);
		}
	}
	return n > 0 ? bits / n : 0.0;
}

Pfsa learnVlmm(const std::vector<Sequence> &train, int K, const VlmmOptions &o)
{
	const Counts counts = countContexts(train, K, o.maxMemory);
	double total = 0;
	for (const Sequence &s : train)
		total += static_cast<double>(s.size());
	// Growth: every context up to L that is frequent enough and whose
	// next-symbol distribution differs enough (weighted KL) from the one of
	// its suffix is added, together with its suffixes (suffix closure).
	std::set<Sequence> tree{ {} };
	for (const auto &[ctx, c] : counts) {
		if (ctx.empty())
			continue;
		double n = 0;
		for (double v : c)
			n += v;
		if (n / total < o.minContextProb)
			continue;
		const std::vector<double> p = smoothed(c, o.smoothing);
		const std::vector<double> ps = smoothed(counts.at(suffixOf(ctx)), o.smoothing);
		double kl = 0;
		for (int k = 0; k < K; ++k)
			if (c[k] > 0)
				kl += p[k] * std::log(p[k] / ps[k]);
		if (n / total * kl > o.minGain || ctx.size() == 1) // order-1 contexts are always kept
			for (Sequence x = ctx; !x.empty(); x = suffixOf(x))
				tree.insert(x);
	}
	return buildPfsa(tree, counts, K, o.smoothing, train);
}

Pfsa learnFirstOrder(const std::vector<Sequence> &train, int K, double smoothing)
{
	const Counts counts = countContexts(train, K, 1);
	std::set<Sequence> tree{ {} };
	for (const auto &[ctx, c] : counts)
		if (ctx.size() == 1)
			tree.insert(ctx);
	return buildPfsa(tree, counts, K, smoothing, train);
}

} // namespace pirouette::learn
