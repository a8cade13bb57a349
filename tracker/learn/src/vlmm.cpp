// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/vlmm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pirouette::learn {

namespace {

// The counted contexts as a suffix trie: the parent of a node is its
// context without the oldest symbol (its suffix), a child prepends one older
// symbol. Parents are created before their children, so the node order is a
// valid order for anything that needs the suffix done first.
class ContextTrie
{
public:
	ContextTrie(const std::vector<Sequence> &seqs, int K, int L, double weight) : K_(K)
	{
		nodes_.push_back(newNode(-1, -1));
		for (const Sequence &s : seqs)
			for (size_t t = 0; t < s.size(); ++t) {
				if (s[t] < 0 || s[t] >= K)
					throw std::invalid_argument("VLMM: symbol out of range");
				int n = 0;
				add(n, s[t], weight);
				for (size_t k = 1; k <= static_cast<size_t>(L) && k <= t; ++k) {
					int c = child(n, s[t - k]);
					if (c < 0) {
						c = static_cast<int>(nodes_.size());
						nodes_[static_cast<size_t>(n)].children.emplace_back(s[t - k], c);
						nodes_.push_back(newNode(n, s[t - k]));
					}
					n = c;
					add(n, s[t], weight);
				}
			}
	}

	bool empty() const { return nodes_[0].total == 0; }

	// Interpolated Witten-Bell down the suffix chain, then the uniform floor
	// (vlmm.h). The floor is part of the parent's distribution as well, so
	// the result mixes the uniform distribution in at every order.
	void smooth(double floor)
	{
		const std::vector<double> uniform(static_cast<size_t>(K_), 1.0 / K_);
		for (Node &x : nodes_) {
			const std::vector<double> &parent =
				x.parent < 0 ? uniform : nodes_[static_cast<size_t>(x.parent)].p;
			for (size_t k = 0; k < x.p.size(); ++k)
				x.p[k] = (1 - floor) * (x.counts[k] + x.types * parent[k]) / (x.total + x.types) +
					 floor / K_;
		}
	}

	// Growth: every context up to L that is frequent enough and whose
	// next-symbol distribution differs enough (weighted KL, Galata et al.
	// 2001) from the one of its suffix is added, together with its suffixes
	// (suffix closure). Order-1 contexts are always kept. Returns a flag per
	// node.
	std::vector<char> grow(const VlmmOptions &o) const
	{
		std::vector<char> tree(nodes_.size(), 0);
		tree[0] = 1;
		const double total = nodes_[0].total;
		for (size_t i = 1; i < nodes_.size(); ++i) {
			const Node &x = nodes_[i];
			if (x.depth > o.maxMemory)
				continue;
			bool add = x.depth == 1;
			if (!add && x.total / total >= o.minContextProb) {
				const std::vector<double> &ps = nodes_[static_cast<size_t>(x.parent)].p;
				double kl = 0;
				for (size_t k = 0; k < ps.size(); ++k)
					kl += x.p[k] * std::log(x.p[k] / ps[k]);
				add = x.total / total * kl > o.minGain;
			}
			for (int n = static_cast<int>(i); add && n >= 0 && !tree[static_cast<size_t>(n)];
			     n = nodes_[static_cast<size_t>(n)].parent)
				tree[static_cast<size_t>(n)] = 1;
		}
		return tree;
	}

	Pfsa pfsa(const std::vector<char> &tree) const
	{
		// Prefix closure (Ron et al.): for t = t' k, t' must be a state so that
		// the automaton never forgets a context it still needs. Every t' is a
		// counted context (t' was followed by k) and states stay
		// suffix-closed. Added states predict like their longest suffix in the
		// grown tree.
		std::vector<char> state = tree;
		std::vector<int> work;
		for (size_t i = 0; i < nodes_.size(); ++i)
			if (tree[i])
				work.push_back(static_cast<int>(i));
		while (!work.empty()) {
			const Sequence t = context(work.back());
			work.pop_back();
			if (t.size() < 2)
				continue;
			for (int n = find(t.rbegin() + 1, t.rend()); n > 0 && !state[static_cast<size_t>(n)];
			     n = nodes_[static_cast<size_t>(n)].parent) {
				state[static_cast<size_t>(n)] = 1;
				work.push_back(n);
			}
		}
		// States in the order of their contexts (oldest symbol first), state 0
		// the empty context.
		std::vector<std::pair<Sequence, int>> order;
		for (size_t i = 0; i < nodes_.size(); ++i)
			if (state[i])
				order.emplace_back(context(static_cast<int>(i)), static_cast<int>(i));
		std::sort(order.begin(), order.end());
		std::vector<int> index(nodes_.size(), -1);
		Pfsa m;
		m.numSymbols = K_;
		for (const auto &[ctx, n] : order) {
			index[static_cast<size_t>(n)] = static_cast<int>(m.contexts.size());
			m.contexts.push_back(ctx);
		}
		const int Q = m.numStates();
		m.transition.resize(Q, K_);
		m.output.resize(Q, K_);
		for (const auto &[ctx, n] : order) {
			const int q = index[static_cast<size_t>(n)];
			int predictor = n;
			while (!tree[static_cast<size_t>(predictor)])
				predictor = nodes_[static_cast<size_t>(predictor)].parent;
			const std::vector<double> &p = nodes_[static_cast<size_t>(predictor)].p;
			for (int k = 0; k < K_; ++k) {
				m.output(q, k) = p[static_cast<size_t>(k)];
				// Longest suffix of ctx k that is a state: states are
				// suffix-closed, so walk from the root while they are.
				int next = 0;
				size_t older = ctx.size();
				for (int at = child(0, k); at > 0 && state[static_cast<size_t>(at)];) {
					next = at;
					if (older == 0)
						break;
					at = child(at, ctx[--older]);
				}
				m.transition(q, k) = index[static_cast<size_t>(next)];
			}
		}
		m.initial = Eigen::VectorXd::Zero(Q);
		return m;
	}

private:
	struct Node {
		int parent;                                // suffix: this context without its oldest symbol
		int symbol;                                // the oldest symbol
		int depth;                                 // context length
		std::vector<std::pair<int, int>> children; // (older symbol, node)
		std::vector<double> counts;                // weighted next-symbol counts
		double total = 0;                          // n(s)
		int types = 0;                             // T(s): distinct next symbols
		std::vector<double> p;                     // smoothed P(. | s)
	};

	Node newNode(int parent, int symbol) const
	{
		Node x{
			parent, symbol, parent < 0 ? 0 : nodes_[static_cast<size_t>(parent)].depth + 1, {}, {}, 0, 0, {}
		};
		x.counts.assign(static_cast<size_t>(K_), 0.0);
		x.p.assign(static_cast<size_t>(K_), 0.0);
		return x;
	}

	void add(int n, int k, double weight)
	{
		Node &x = nodes_[static_cast<size_t>(n)];
		x.types += x.counts[static_cast<size_t>(k)] == 0;
		x.counts[static_cast<size_t>(k)] += weight;
		x.total += weight;
	}

	int child(int n, int symbol) const
	{
		for (const auto &[s, c] : nodes_[static_cast<size_t>(n)].children)
			if (s == symbol)
				return c;
		return -1;
	}

	// The node of the context whose symbols, newest first, are [begin, end).
	template<typename It>
	int find(It begin, It end) const
	{
		int n = 0;
		for (It it = begin; it != end && n >= 0; ++it)
			n = child(n, *it);
		return n;
	}

	Sequence context(int n) const // oldest symbol first
	{
		Sequence s;
		for (; n > 0; n = nodes_[static_cast<size_t>(n)].parent)
			s.push_back(nodes_[static_cast<size_t>(n)].symbol);
		return s;
	}

	int K_;
	std::vector<Node> nodes_;
};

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
	ContextTrie counts(train, K, o.maxMemory, o.countWeight);
	if (counts.empty())
		throw std::invalid_argument("VLMM: no training symbols");
	counts.smooth(o.smoothing);
	Pfsa m = counts.pfsa(counts.grow(o));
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
// borders a block that is not kept. The block boundaries are the same frame
// indices in all offsets of a clip (from its shortest offset; the last block
// takes what a longer offset has beyond), so no frame is held out in one
// offset and trained on in another.
std::vector<Sequence> blockSequences(const std::vector<ClipLabels> &clips, const std::vector<bool> &keep, int guard)
{
	const size_t F = keep.size();
	std::vector<Sequence> out;
	for (const ClipLabels &clip : clips) {
		size_t T = std::numeric_limits<size_t>::max();
		for (const Sequence &s : clip)
			T = std::min(T, s.size());
		for (const Sequence &s : clip) {
			const auto bound = [&](size_t f) {
				return f == F ? s.size() : T * f / F;
			};
			for (size_t f = 0; f < F;) {
				if (!keep[f]) {
					++f;
					continue;
				}
				size_t g = f;
				while (g < F && keep[g])
					++g;
				size_t lo = bound(f), hi = bound(g);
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
		ContextTrie counts(tr, K, base.maxMemory, base.countWeight);
		if (counts.empty())
			continue;
		r.symbols += symbols(te);
		for (size_t i = 0; i < sel.smoothings.size(); ++i) {
			counts.smooth(sel.smoothings[i]);
			VlmmOptions o = base;
			o.maxMemory = 1;
			r.fomm[i] += counts.pfsa(counts.grow(o)).bits(te);
			o.maxMemory = base.maxMemory;
			for (size_t j = 0; j < sel.minGains.size(); ++j) {
				o.minGain = sel.minGains[j];
				r.vlmm[i][j] += counts.pfsa(counts.grow(o)).bits(te);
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
	// No symbols is no evidence, not a perfect score of 0 bits.
	if (!(n > 0))
		throw std::invalid_argument("VLMM log-loss: no symbols to score");
	return bits(seqs) / n;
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
	if (!(n > 0))
		throw std::invalid_argument("VLMM evaluation: the held-out blocks contain no symbols");
	r.vlmmBits /= n;
	r.fommBits /= n;
	r.heldoutSymbols = static_cast<int>(n);
	r.vlmm = base;
	r.fomm = base;
	choose(gridBits(clips, K, base, sel, -1), sel, r.vlmm, r.fomm);
	return r;
}

} // namespace pirouette::learn
