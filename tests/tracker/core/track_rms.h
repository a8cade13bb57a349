// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared by the particle-filter and baseline tests: runs a tracker along the
// synthetic model's true motion, scoring against the true pose.

#include <cmath>

#include <gtest/gtest.h>

#include "pirouette/core/gp_mean.h"

#include "synthetic_model.h"

namespace pirouette::core::coretest {

// RMS joint-angle error (rad) over frames [skip, frames), the truth starting
// at phase phase0 of the circle.
inline double trackRms(PoseTracker &tracker, const SyntheticModel &sm, int frames, int skip, float phase0 = 0.3f)
{
	GpMean truthGp;
	int outputs[19];
	for (int j = 0; j < 19; ++j)
		outputs[j] = j;
	EXPECT_TRUE(truthGp.init(sm.model.gp, outputs, 19));
	TargetPoseScorer scorer;
	double sum = 0;
	int count = 0;
	for (int t = 0; t < frames; ++t) {
		float x[8];
		sm.truthLatent(t, phase0, x);
		truthGp.evaluate(x, scorer.target.jointAngles);
		EXPECT_TRUE(tracker.predict());
		EXPECT_TRUE(tracker.update(scorer));
		if (t >= skip) {
			const Pose &p = tracker.estimate().pose;
			for (int j = 0; j < 19; ++j) {
				const double e = p.jointAngles[j] - scorer.target.jointAngles[j];
				sum += e * e;
				count++;
			}
		}
	}
	return std::sqrt(sum / count);
}

} // namespace pirouette::core::coretest
