// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <vector>

#include <Eigen/Dense>

namespace pirouette::learn {

using Sequence = std::vector<int>;

// Variable length Markov model (§5.2) learnt as a probabilistic suffix tree
// (Ron, Singer & Tishby 1996; growth criterion of Galata et al. 2001) and
// converted to a PFSA M = (Q, K, tau, gamma, s).
//
// Every context's next-symbol distribution is interpolated Witten-Bell
// (Witten & Bell 1991; "interpolated WB" of Chen & Goodman 1999): the counts
// after s, backed off to the smoothed distribution of its suffix with weight
// T(s) / (n(s) + T(s)) (T = distinct symbols seen after s, n = weighted count),
// the empty context backing off to uniform, and then mixed with Ron et al.'s
// uniform floor: (1 - smoothing) P_WB(k | s) + smoothing / K.
struct VlmmOptions {
	int maxMemory = 5;            // L
	double minContextProb = 1e-3; // P_min: contexts rarer than this are not considered
	double minGain = 1e-3;        // epsilon: P(s') KL(P(.|s') || P(.|suffix)) in nats to add s'
	double smoothing = 0.05;      // gamma_min: uniform floor in every context
	double countWeight = 1;       // weight of one observed symbol in n(s) (1 / phase offsets)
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

	// Total bits of the sequences, starting each in state 0.
	double bits(const std::vector<Sequence> &seqs) const;
	// Bits per symbol; throws std::invalid_argument when seqs hold no symbol
	// (an empty input is no evidence, not a perfect score).
	double logLoss(const std::vector<Sequence> &seqs) const;
};

Pfsa learnVlmm(const std::vector<Sequence> &train, int numSymbols, const VlmmOptions &options = {});

// First-order Markov model as a PFSA (states = last symbol, plus the empty
// start state) with the same smoothing (options.maxMemory is ignored): the
// baseline of §7. It equals learnVlmm with maxMemory = 1.
Pfsa learnFirstOrder(const std::vector<Sequence> &train, int numSymbols, const VlmmOptions &options = {});

// The label sequences of one clip, one per phase offset; index t of every
// offset is the same tracking frame (within one super-sampled frame).
using ClipLabels = std::vector<Sequence>;

// Held-out evaluation by k-fold over contiguous time blocks: every clip's
// time axis is cut into `folds` equal blocks; fold f holds out block f of
// every clip and of all its phase offsets at once (the offsets are nearly
// identical copies, so holding out one but training on another would leak),
// and trains on the rest, cut at the held-out block and trimmed by `guard`
// frames on each side (the augmented velocity of the first frame after the
// block is computed from a frame inside it). minGain and smoothing are chosen
// from the grids by the same k-fold within the training blocks (nested), for
// the VLMM and for the first-order model alike.
struct VlmmSelection {
	int folds = 5;
	int guard = 1;
	std::vector<double> minGains{ 0, 1e-4, 1e-3, 1e-2, 1e-1 };
	std::vector<double> smoothings{ 0.01, 0.03, 0.1, 0.3 };
};

struct VlmmEvaluation {
	double vlmmBits = 0, fommBits = 0; // held-out bits/symbol pooled over the outer folds
	int heldoutSymbols = 0;
	VlmmOptions vlmm; // chosen by k-fold on all the data: for the shipped model
	VlmmOptions fomm;
};

// `base` gives maxMemory, minContextProb and countWeight. Throws
// std::invalid_argument when the held-out blocks hold no symbol.
VlmmEvaluation evaluateVlmm(const std::vector<ClipLabels> &clips, int numSymbols, const VlmmOptions &base,
			    const VlmmSelection &selection = {});

} // namespace pirouette::learn
