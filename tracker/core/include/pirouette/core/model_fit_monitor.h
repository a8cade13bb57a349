// SPDX-License-Identifier: Apache-2.0
#pragma once

// "Out of model": the motion in front of the cameras is not one the learnt
// model contains (e.g. side twists in front of a jumping-jack model). The
// evidence stage's blob fit follows the voxels whatever the motion, but the
// particles can only take poses of the model's latent space (the GP mean,
// eq. (2)), so no particle comes close to the fitted blobs and the
// estimate's divergence D (eq. (6), the blob shapes only: the colour term
// is switched on after a warm-up and would shift the level) stays high;
// and often the best fit is poor enough that the frame is lost and searched
// (§6.1). This monitor averages, over the last `window` frames of a track,
// ln D of each tracked frame and `lostLogDivergence` for each frame without
// an estimate (lost, re-acquiring), and raises the flag when the mean
// rises above `onLogDivergence`, dropping it again only below
// `offLogDivergence` (hysteresis). The thresholds are calibrated on
// held-out takes of the model's own motion (docs/results.md "Tracker
// pipeline"). Allocation-free; the window is a fixed ring.

#include <array>
#include <cstddef>

namespace pirouette::core {

struct ModelFitMonitorConfig {
	int window = 15;                 // frames averaged (1..kMaxWindow); 0 disables the flag
	int warmup = 8;                  // tracked frames ignored after the first acquisition (its transient)
	float onLogDivergence = 0.65f;   // flag when the window mean exceeds this
	float offLogDivergence = 0.45f;  // clear when it falls below this (<= onLogDivergence)
	float lostLogDivergence = 2.5f;  // what a frame without an estimate adds to the window
	float flaggedConfidence = 0.25f; // confidence multiplier while flagged
};

class ModelFitMonitor
{
public:
	static constexpr int kMaxWindow = 64;

	bool configure(const ModelFitMonitorConfig &config); // false: out of range (then off)
	const ModelFitMonitorConfig &config() const { return config_; }
	// A new track (the first acquisition): the window restarts, the flag
	// drops, the next `warmup` tracked frames are skipped. Re-initialisations
	// within the track (lost, heading turned) keep everything: the motion
	// has not changed because the particles restarted.
	void restart();
	// One tracked frame's divergence; returns the flag.
	bool add(float divergence);
	// A frame of the track without an estimate (lost, searching); returns
	// the flag. Ignored before the first tracked frame after restart().
	bool addLost();
	bool outOfModel() const { return flagged_; }
	double meanLogDivergence() const { return count_ ? sum_ / count_ : 0.0; }

private:
	ModelFitMonitorConfig config_{};
	bool push(float value);

	bool flagged_ = false;
	bool started_ = false; // a tracked frame since restart()
	int count_ = 0, head_ = 0, skip_ = 0;
	double sum_ = 0.0;
	std::array<float, kMaxWindow> values_{};
};

} // namespace pirouette::core
