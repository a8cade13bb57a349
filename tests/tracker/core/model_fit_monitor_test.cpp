// SPDX-License-Identifier: Apache-2.0
// The out-of-model flag's window, warm-up and hysteresis (model_fit_monitor.h).
#include "pirouette/core/model_fit_monitor.h"

#include <cmath>

#include <gtest/gtest.h>

using namespace pirouette::core;

namespace {

ModelFitMonitorConfig config()
{
	ModelFitMonitorConfig c;
	c.window = 4;
	c.warmup = 2;
	c.onLogDivergence = 1.f;
	c.offLogDivergence = 0.5f;
	return c;
}

} // namespace

TEST(ModelFitMonitor, RaisesWithinTheWindowAndDropsWithHysteresis)
{
	ModelFitMonitor m;
	ASSERT_TRUE(m.configure(config()));
	const float in = std::exp(0.2f), out = std::exp(2.f), between = std::exp(0.8f);
	// Warm-up: the acquisition transient is ignored even when far off.
	EXPECT_FALSE(m.add(std::exp(5.f)));
	EXPECT_FALSE(m.add(std::exp(5.f)));
	for (int i = 0; i < 10; ++i)
		EXPECT_FALSE(m.add(in));
	// Out of model: flagged once the window mean passes 1 (0.2*2 + 2*2 = 4.4 / 4 > 1 after 2 frames).
	int raisedAt = -1;
	for (int i = 0; i < 6 && raisedAt < 0; ++i)
		if (m.add(out))
			raisedAt = i;
	EXPECT_EQ(raisedAt, 1);
	for (int i = 0; i < 6; ++i)
		EXPECT_TRUE(m.add(out));
	// Between the thresholds: stays raised (hysteresis).
	for (int i = 0; i < 8; ++i)
		EXPECT_TRUE(m.add(between));
	// Back in the model: dropped.
	bool dropped = false;
	for (int i = 0; i < 8 && !dropped; ++i)
		dropped = !m.add(in);
	EXPECT_TRUE(dropped);
	// Between the thresholds from below: not raised.
	for (int i = 0; i < 8; ++i)
		EXPECT_FALSE(m.add(between));
}

TEST(ModelFitMonitor, RestartDropsTheFlagAndWarmsUpAgain)
{
	ModelFitMonitor m;
	ASSERT_TRUE(m.configure(config()));
	for (int i = 0; i < 8; ++i)
		m.add(std::exp(3.f));
	ASSERT_TRUE(m.outOfModel());
	m.restart();
	EXPECT_FALSE(m.outOfModel());
	for (int i = 0; i < 5; ++i) // warm-up 2 + a window of 4 not yet full
		EXPECT_FALSE(m.add(std::exp(3.f)));
	EXPECT_TRUE(m.add(std::exp(3.f)));
}

// A frame without an estimate (lost, searching) adds lostLogDivergence: a
// motion the model cannot follow is lost often, and those frames must not
// hold the flag down. Before the first tracked frame and during the warm-up
// they count for nothing.
TEST(ModelFitMonitor, LostFramesCountAsFarOffOnceTheTrackStarted)
{
	ModelFitMonitor m;
	ModelFitMonitorConfig c = config();
	c.lostLogDivergence = 3.f;
	ASSERT_TRUE(m.configure(c));
	// No track yet (the scene before acquisition): ignored.
	for (int i = 0; i < 10; ++i)
		EXPECT_FALSE(m.addLost());
	EXPECT_EQ(m.meanLogDivergence(), 0.0);
	// First tracked frame, then lost within the warm-up: ignored too.
	EXPECT_FALSE(m.add(std::exp(0.f)));
	EXPECT_FALSE(m.addLost());
	EXPECT_FALSE(m.add(std::exp(0.f))); // warm-up ends here (2 frames)
	for (int i = 0; i < 4; ++i)
		EXPECT_FALSE(m.add(std::exp(0.f)));
	EXPECT_NEAR(m.meanLogDivergence(), 0.0, 1e-6);
	// Tracked frames that fit, between lost ones: (0 + 3) / 2 > 1 on average.
	int raisedAt = -1;
	for (int i = 0; i < 8 && raisedAt < 0; ++i)
		if (i % 2 ? m.add(std::exp(0.f)) : m.addLost())
			raisedAt = i;
	EXPECT_EQ(raisedAt, 2); // 3 / 4 = 0.75 after one lost frame; 6 / 4 > 1 after the second
	EXPECT_NEAR(m.meanLogDivergence(), 1.5, 1e-5);
}

TEST(ModelFitMonitor, ReinitialisationsWithinTheTrackKeepTheWindow)
{
	// The pipeline calls restart() only on the first acquisition: a lost
	// and re-acquired track keeps adding to the same window (and flag).
	ModelFitMonitor m;
	ModelFitMonitorConfig c = config();
	c.lostLogDivergence = 3.f;
	ASSERT_TRUE(m.configure(c));
	for (int i = 0; i < 6; ++i)
		m.add(std::exp(0.f));
	for (int i = 0; i < 2; ++i)
		m.addLost();
	EXPECT_TRUE(m.add(std::exp(0.f))); // window 3, 3, 0, 0 after the 2 lost: mean 1.5
	EXPECT_NEAR(m.meanLogDivergence(), 1.5, 1e-5);
}

TEST(ModelFitMonitor, NonFiniteCountsAsFarOffAndBadConfigsAreRefused)
{
	ModelFitMonitor m;
	ModelFitMonitorConfig c = config();
	c.warmup = 0;
	ASSERT_TRUE(m.configure(c));
	for (int i = 0; i < 4; ++i)
		m.add(INFINITY);
	EXPECT_TRUE(m.outOfModel());
	c.offLogDivergence = 2.f; // above on
	EXPECT_FALSE(m.configure(c));
	EXPECT_FALSE(m.add(INFINITY)); // refused config: off
	c = config();
	c.window = 0;
	ASSERT_TRUE(m.configure(c));
	EXPECT_FALSE(m.add(INFINITY));
	c = config();
	c.lostLogDivergence = NAN;
	EXPECT_FALSE(m.configure(c));
}
