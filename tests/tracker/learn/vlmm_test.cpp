// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/vlmm.h"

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

} // namespace

TEST(Vlmm, FirstOrderDataGivesFirstOrderModel)
{
	const auto train = markovChain(20, 1000, 1);
	const Pfsa m = learnVlmm(train, 4, { 5, 1e-3, 1e-3, 1e-3 });
	EXPECT_EQ(m.maxContextLength(), 1);
	const auto test = markovChain(5, 1000, 2);
	const Pfsa f = learnFirstOrder(train, 4);
	EXPECT_NEAR(m.logLoss(test), f.logLoss(test), 1e-9);
	// PFSA invariants: rows are distributions, s sums to 1.
	for (int q = 0; q < m.numStates(); ++q)
		EXPECT_NEAR(m.output.row(q).sum(), 1.0, 1e-12);
	EXPECT_NEAR(m.initial.sum(), 1.0, 1e-12);
}

TEST(Vlmm, CapturesLongerDependency)
{
	const auto train = sharedPrototype(20, 100, 3);
	const auto test = sharedPrototype(5, 100, 4);
	const Pfsa m = learnVlmm(train, 5, { 5, 1e-3, 1e-3, 1e-3 });
	const Pfsa f = learnFirstOrder(train, 5);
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
	const Pfsa m = learnVlmm(train, 5, { 2, 1e-3, 1e-3, 1e-3 });
	EXPECT_LE(m.maxContextLength(), 2);
}
