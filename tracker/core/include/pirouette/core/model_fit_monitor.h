// SPDX-License-Identifier: Apache-2.0
#pragma once

// "Out of model": the motion in front of the cameras is not one the learnt
// model contains (e.g. side twists in front of a jumping-jack model). The
// evidence stage's blob fit follows the voxels whatever the motion, but the
// particles can only take poses of the model's latent space (the GP mean,
// eq. (2)), so no particle comes close to the fitted blobs and the
// estimate's divergence D (eq. (6), the blob shapes only: the colour term
// is switched on after a warm-up and would shift the level) stays high.
// This monitor averages ln D over a short window of tracked frames and
// raises the flag when
// the mean rises above `onLogDivergence`, dropping it again only below
// `offLogDivergence` (hysteresis). The thresholds are calibrated on
// held-out takes of the model's own motion (docs/results.md "Tracker
// pipeline"). Allocation-free; the window is a fixed ring.

#include <array>
#include <cstddef>

namespace pirouette::core {

struct ModelFitMonitorConfig {
	int window = 8;                  // tracked frames averaged (1..kMaxWindow); 0 disables the flag
	int warmup = 8;                  // tracked frames ignored after a (re)initialisation (acquisition transient)
	float onLogDivergence = 1.4f;    // flag when the window mean of ln D exceeds this
	float offLogDivergence = 1.2f;   // clear when it falls below this (<= onLogDivergence)
	float flaggedConfidence = 0.25f; // confidence multiplier while flagged
};

class ModelFitMonitor
{
public:
	static constexpr int kMaxWindow = 64;

	bool configure(const ModelFitMonitorConfig &config); // false: out of range (then off)
	const ModelFitMonitorConfig &config() const { return config_; }
	// A new track (the first acquisition): the window restarts, the flag drops.
	void restart();
	// A re-initialisation within the track (lost, heading turned): the next
	// `warmup` frames are skipped, the window and the flag are kept (the
	// motion has not changed because the particles restarted).
	void pause() { skip_ = config_.warmup; }
	// One tracked frame's divergence; returns the flag.
	bool add(float divergence);
	bool outOfModel() const { return flagged_; }
	double meanLogDivergence() const { return count_ ? sum_ / count_ : 0.0; }

private:
	ModelFitMonitorConfig config_{};
	bool flagged_ = false;
	int count_ = 0, head_ = 0, skip_ = 0;
	double sum_ = 0.0;
	std::array<float, kMaxWindow> values_{};
};

} // namespace pirouette::core
