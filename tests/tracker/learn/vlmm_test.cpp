// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/vlmm.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

using namespace pirouette::learn;

namespace {

std::vector<Sequence> markovChain(int count, int length, unsigned seed)
{
	// 4-state first-order chain with distinct rows.
	const double T[4][4] = {
		{ 0.1, 0.6, 0.2, 0.1 }, { 0.3, 0.1, 0.5, 0.1 }, { 0.2, 0.2, 0.1, 0.5 }, { 0.6, 0.1, 0.2, 0.1 }
	};
	std::mt19937 rng(seed);
	std::vector<Sequence> out;
	for (int c = 0; c < count; ++c) {
		Sequence s{ 0 };
		for (int t = 1; t < length; ++t) {
			std::discrete_distribution<int> d(T[s.back()], T[s.back()] + 4);
			s.push_back(d(rng));
		}
		out.push_back(s);
	}
	return out;
}

// Two motions sharing a middle prototype: 0 1 2 and 3 1 4, chosen at random.
// After 1, the next symbol is determined by the symbol before it (memory 2).
std::vector<Sequence> sharedPrototype(int count, int reps, unsigned seed)
{
	std::mt19937 rng(seed);
	std::bernoulli_distribution coin(0.5);
	std::vector<Sequence> out;
	for (int c = 0; c < count; ++c) {
		Sequence s;
		for (int r = 0; r < reps; ++r) {
			const bool a = coin(rng);
			for (int k : a ? Sequence{ 0, 0, 1, 1, 2, 2 } : Sequence{ 3, 3, 1, 1, 4, 4 })
				s.push_back(k);
		}
		out.push_back(s);
	}
	return out;
}

// Clips of one phase offset each, for the k-fold evaluation.
std::vector<ClipLabels> asClips(const std::vector<Sequence> &seqs)
{
	std::vector<ClipLabels> clips;
	for (const Sequence &s : seqs)
		clips.push_back({ s });
	return clips;
}

// Every gamma row is a distribution with no zero entry, tau(q, k) is the
// longest suffix of context(q) k that is a state (so the state after any
// history is its longest suffix among the states), s is a distribution.
void expectValidPfsa(const Pfsa &m)
{
	const int Q = m.numStates(), K = m.numSymbols;
	ASSERT_EQ(m.transition.rows(), Q);
	ASSERT_EQ(m.transition.cols(), K);
	ASSERT_EQ(m.output.rows(), Q);
	ASSERT_EQ(m.output.cols(), K);
	ASSERT_EQ(m.initial.size(), Q);
	EXPECT_TRUE(m.contexts[0].empty());
	for (int q = 0; q < Q; ++q) {
		EXPECT_NEAR(m.output.row(q).sum(), 1.0, 1e-12) << q;
		EXPECT_GT(m.output.row(q).minCoeff(), 0.0) << q;
		for (int k = 0; k < K; ++k) {
			const int next = m.transition(q, k);
			ASSERT_GE(next, 0);
			ASSERT_LT(next, Q);
			Sequence want = m.contexts[q];
			want.push_back(k);
			while (std::find(m.contexts.begin(), m.contexts.end(), want) == m.contexts.end())
				want.erase(want.begin());
			EXPECT_EQ(m.contexts[next], want) << q << " " << k;
		}
	}
	EXPECT_GE(m.initial.minCoeff(), 0.0);
	EXPECT_NEAR(m.initial.sum(), 1.0, 1e-12);
}

const VlmmOptions kOptions{ .maxMemory = 5, .minContextProb = 1e-3, .minGain = 1e-3, .smoothing = 1e-3 };

} // namespace

TEST(Vlmm, FirstOrderDataGivesFirstOrderModel)
{
	const auto train = markovChain(20, 1000, 1);
	const Pfsa m = learnVlmm(train, 4, kOptions);
	EXPECT_EQ(m.maxContextLength(), 1);
	const auto test = markovChain(5, 1000, 2);
	const Pfsa f = learnFirstOrder(train, 4, kOptions);
	EXPECT_NEAR(m.logLoss(test), f.logLoss(test), 1e-9);
	expectValidPfsa(m);
}

TEST(Vlmm, CapturesLongerDependency)
{
	const auto train = sharedPrototype(20, 100, 3);
	const auto test = sharedPrototype(5, 100, 4);
	const Pfsa m = learnVlmm(train, 5, kOptions);
	const Pfsa f = learnFirstOrder(train, 5, kOptions);
	// The state after "0 1 1" must predict 2, after "3 1 1" must predict 4:
	// memory 3 is needed (two 1s in a row), and nothing longer.
	EXPECT_EQ(m.maxContextLength(), 3);
	int q = 0;
	for (int k : { 0, 1, 1 })
		q = m.transition(q, k);
	EXPECT_GT(m.output(q, 2), 0.99);
	q = 0;
	for (int k : { 3, 1, 1 })
		q = m.transition(q, k);
	EXPECT_GT(m.output(q, 4), 0.99);
	EXPECT_LT(m.logLoss(test), f.logLoss(test) - 0.1);
}

TEST(Vlmm, MemoryIsBoundedByL)
{
	const auto train = sharedPrototype(10, 100, 5);
	VlmmOptions o = kOptions;
	o.maxMemory = 2;
	const Pfsa m = learnVlmm(train, 5, o);
	EXPECT_LE(m.maxContextLength(), 2);
}

TEST(Vlmm, PfsaIsValidForEverySmoothing)
{
	const auto train = sharedPrototype(10, 100, 6);
	for (double smoothing : { 1e-6, 1e-3, 0.1, 0.5 })
		for (double weight : { 1.0, 0.1 }) {
			VlmmOptions o = kOptions;
			o.smoothing = smoothing;
			o.countWeight = weight;
			const Pfsa m = learnVlmm(train, 6, o); // symbol 5 never occurs
			EXPECT_EQ(m.maxContextLength(), 3);
			expectValidPfsa(m);
			expectValidPfsa(learnFirstOrder(train, 6, o));
		}
}

// A transition never seen after a long context backs off to its suffixes
// (Witten-Bell), not only to the uniform floor: 2 after "3 1 1" never
// occurs, but 2 is a common symbol after "1 1", so it gets more than the
// floor smoothing / K, and more than 0, which never follows "1 1".
TEST(Vlmm, UnseenTransitionBacksOffToShorterContexts)
{
	const auto train = sharedPrototype(20, 100, 7);
	const Pfsa m = learnVlmm(train, 5, kOptions);
	int q = 0;
	for (int k : { 3, 1, 1 })
		q = m.transition(q, k);
	EXPECT_GT(m.output(q, 2), 2 * kOptions.smoothing / 5);
	EXPECT_GT(m.output(q, 2), m.output(q, 0));
}

// The k-fold evaluation over time blocks with the nested choice of minGain
// and smoothing: on first-order data the VLMM is not worse than first order;
// with a longer dependency it is clearly better.
TEST(Vlmm, HeldOutVlmmNotWorseThanFirstOrder)
{
	VlmmOptions base = kOptions;
	const VlmmEvaluation first = evaluateVlmm(asClips(markovChain(6, 500, 8)), 4, base);
	EXPECT_EQ(first.heldoutSymbols, 3000); // every symbol held out exactly once
	EXPECT_LE(first.vlmmBits, first.fommBits + 0.005);
	EXPECT_EQ(learnVlmm(markovChain(6, 500, 8), 4, first.vlmm).maxContextLength(), 1);

	const VlmmEvaluation longer = evaluateVlmm(asClips(sharedPrototype(6, 80, 9)), 5, base);
	EXPECT_LT(longer.vlmmBits, longer.fommBits - 0.1);
}

// The phase offsets of a clip are held out together: with two identical
// offsets of i.i.d. symbols, training on one offset's copy of a held-out block
// would let a long context memorise it (min_gain 0, smoothing 0.01 then
// scores 0.28 bits on its training data, against log2 10 = 3.32 bits).
TEST(Vlmm, HeldOutBlocksDoNotLeakThroughPhaseOffsets)
{
	std::mt19937 rng(10);
	std::uniform_int_distribution<int> symbol(0, 9);
	std::vector<ClipLabels> clips;
	for (int c = 0; c < 3; ++c) {
		Sequence s;
		for (int t = 0; t < 150; ++t)
			s.push_back(symbol(rng));
		Sequence longer = s;
		longer.push_back(symbol(rng)); // offsets may differ in length by one frame
		clips.push_back({ s, longer });
	}
	VlmmSelection sel; // the grid points a leak would favour, and the opposite ones
	sel.minGains = { 0, 1e-2 };
	sel.smoothings = { 0.01, 0.3 };
	const VlmmEvaluation e = evaluateVlmm(clips, 10, kOptions, sel);
	EXPECT_EQ(e.heldoutSymbols, 3 * 301);
	EXPECT_GT(e.vlmmBits, 3.2);
	EXPECT_GT(e.fommBits, 3.2);
}

TEST(Vlmm, EmptyInputIsNoEvidenceNotAPerfectScore)
{
	const Pfsa m = learnVlmm(markovChain(5, 200, 3), 4, kOptions);
	EXPECT_THROW(m.logLoss({}), std::invalid_argument);
	EXPECT_THROW(m.logLoss({ Sequence{}, Sequence{} }), std::invalid_argument);
	EXPECT_DOUBLE_EQ(m.bits({}), 0.0); // total bits of nothing is 0, per symbol it is undefined
	EXPECT_GT(m.logLoss(markovChain(1, 50, 4)), 0.0);
	// Clips too short to leave a symbol in any held-out block.
	EXPECT_THROW(evaluateVlmm({ ClipLabels{ Sequence{} } }, 4, kOptions), std::invalid_argument);
}
