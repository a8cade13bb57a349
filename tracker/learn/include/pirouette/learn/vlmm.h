// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <vector>

#include <Eigen/Dense>

namespace pirouette::learn {

using Sequence = std::vector<int>;

// Variable length Markov model (§5.2) learnt as a probabilistic suffix tree
// (Ron, Singer & Tishby 1994; growth criterion of Galata et al. 2001) and
// converted to a PFSA M = (Q, K, tau, gamma, s).
struct VlmmOptions {
	int maxMemory = 5;            // L
	double minContextProb = 1e-3; // P_min: contexts rarer than this are not considered
	double minGain = 1e-3;        // epsilon: P(s') KL(P(.|s') || P(.|suffix)) in nats to add s'
	double smoothing = 1e-3;      // gamma_min total mass spread over the K symbols
};

// Contexts are stored oldest symbol first, most recent last.
struct Pfsa {
	int numSymbols = 0;             // |K|
	std::vector<Sequence> contexts; // Q: the context each state stands for (state 0: empty)
	Eigen::MatrixXi transition;     // tau: Q x K, next state after emitting k
	Eigen::MatrixXd output;         // gamma: Q x K, P(next symbol k | state q), rows sum to 1
	Eigen::VectorXd initial;        // s: Q, distribution over states (training occupancy)
	int numStates() const { return static_cast<int>(contexts.size()); }
	int maxContextLength() const;

	// Bits per symbol of the sequences, starting each in state 0.
	double logLoss(const std::vector<Sequence> &seqs) const;
};

Pfsa learnVlmm(const std::vector<Sequence> &train, int numSymbols, const VlmmOptions &options = {});

// First-order Markov model as a PFSA (states = last symbol, plus the empty
// start state), with the same smoothing: the baseline of §7.
Pfsa learnFirstOrder(const std::vector<Sequence> &train, int numSymbols, double smoothing = 1e-3);

} // namespace pirouette::learn
