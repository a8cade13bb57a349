// SPDX-License-Identifier: Apache-2.0
#pragma once

// The front/back decision of the frame pipeline as a two-hypothesis test that
// runs for the whole track. A jumping jack (or any nearly front/back
// symmetric motion) fits the voxels almost as well from the pose turned by
// 180 degrees about the vertical as from the true one, so no single frame
// tells the heading (docs/results.md "What limits accuracy", item 1). The
// pipeline therefore keeps the turned hypothesis alive beside the tracked
// one: on the checked frames it fits the voxels from the turned estimate as
// well, and hands this monitor two per-frame statistics,
//   gain      = quality(fit from the turned pose) - quality(tracked fit)
//   logRatio  = ln D(turned pose || its fit) - ln D(estimate || its fit)
// (D: the blob KL of eq. (6), the particles' likelihood). The turned heading
// wins when, over a window of checked frames, its fit is better on average
// by more than a margin AND it does not agree much worse with its own fit
// (mean logRatio below a bound, 0.3) -- a fit can end better from the turned
// pose only by moving its blobs away from it, which is no evidence for the
// turned heading. The bound is not 0: the tracked estimate is the filter's
// optimum against its fit and the turned pose is not, so the ratio is
// biased upwards (on jumping jacks right and reversed windows both have
// positive means, docs/results.md "Tracker pipeline").
//
// Two phases:
//  - acquisition (after every (re)initialisation): one decision after
//    `window` checked frames, margin `acquireMargin`; before that, from
//    `earlyChecks` checks on, an early turn when the mean gain over the
//    checks so far exceeds the larger `earlyMargin` (a reversed start
//    publishes a pose ~450 mm off on every frame it waits; a clear gain
//    needs no full window, an unclear one still gets it);
//  - steady (afterwards, for as long as the track lasts): a sliding window
//    over the last `window` checks, evaluated on every check, with the
//    stricter `steadyMargin` (hysteresis: a track that passed the
//    acquisition test needs more evidence to turn), checks every `period`
//    tracked frames. After a turn no check runs for `holdoff` frames, and the
//    window restarts empty, so a turn is never undone by the evidence that
//    caused it.
// Allocation-free; the window lives in a fixed ring.

#include <array>
#include <cstddef>
#include <cstdint>

namespace pirouette::core {

struct HeadingMonitorConfig {
	int window = 12;                 // checked frames per decision (1..kMaxWindow); 0 disables the monitor
	float acquireMargin = 0.005f;    // mean quality gain needed in the acquisition phase
	float acquireMaxLogRatio = 0.3f; // acquisition phase: mean logRatio must be below this
	int earlyChecks = 0;             // acquisition: early turn from this many checks on (0: off)
	float earlyMargin = 0.03f;       // ... when the mean gain so far exceeds this
	float steadyMargin = 0.01f;      // ... in the steady phase; < 0 disables the steady phase
	float steadyMaxLogRatio = 0.3f;  // steady phase: mean logRatio must be below this
	int period = 1;                  // steady phase: check every period-th tracked frame
	int holdoff = 12;                // tracked frames after a turn before checking resumes
};

class HeadingMonitor
{
public:
	static constexpr int kMaxWindow = 64;
	enum class Phase : uint8_t { Off, Acquisition, Steady };

	// false if a field is out of range (then the monitor stays off).
	bool configure(const HeadingMonitorConfig &config);
	const HeadingMonitorConfig &config() const { return config_; }

	// A (re)initialisation: the heading is new, test it from scratch.
	void restart();
	// The tracked heading was just turned by 180 degrees on this monitor's
	// decision: steady phase after the holdoff, empty window.
	void turned();

	// Called once per tracked frame: true when this frame should be checked
	// (the caller then fits from the turned pose and calls add()).
	bool due();
	// One checked frame's statistics; true: turn the tracked heading now.
	bool add(float gain, float logRatio);

	Phase phase() const { return phase_; }
	int samples() const { return count_; }
	// Means over the current window (0 when empty).
	double meanGain() const { return count_ ? sumGain_ / count_ : 0.0; }
	double meanLogRatio() const { return count_ ? sumRatio_ / count_ : 0.0; }

private:
	HeadingMonitorConfig config_{};
	Phase phase_ = Phase::Off;
	int wait_ = 0;  // tracked frames until the next check
	int count_ = 0; // samples in the window
	int head_ = 0;  // ring position of the next sample
	double sumGain_ = 0.0, sumRatio_ = 0.0;
	std::array<float, kMaxWindow> gain_{}, ratio_{};
};

} // namespace pirouette::core
