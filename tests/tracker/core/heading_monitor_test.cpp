// SPDX-License-Identifier: Apache-2.0
// The front/back decision's two phases (heading_monitor.h): one decision at
// the end of the acquisition window, then a sliding window with the stricter
// margin, a holdoff after a turn, and the agreement condition.
#include "pirouette/core/heading_monitor.h"

#include <gtest/gtest.h>

using namespace pirouette::core;

namespace {

HeadingMonitorConfig config()
{
	HeadingMonitorConfig c;
	c.window = 4;
	c.acquireMargin = 0.005f;
	c.steadyMargin = 0.02f;
	c.steadyMaxLogRatio = 0.1f;
	c.period = 1;
	c.holdoff = 3;
	return c;
}

// Feeds one tracked frame; returns whether the monitor asked to turn.
bool frame(HeadingMonitor &m, float gain, float ratio) { return m.due() && m.add(gain, ratio); }

} // namespace

TEST(HeadingMonitor, AcquisitionDecidesOnceAfterTheWindow)
{
	HeadingMonitor m;
	ASSERT_TRUE(m.configure(config()));
	m.restart();
	EXPECT_EQ(m.phase(), HeadingMonitor::Phase::Acquisition);
	for (int i = 0; i < 3; ++i)
		EXPECT_FALSE(frame(m, 0.05f, -0.2f)); // better turned, but the window is not full
	EXPECT_TRUE(frame(m, 0.05f, -0.2f));
	m.turned();
	EXPECT_EQ(m.phase(), HeadingMonitor::Phase::Steady);
	// Holdoff: no checks for 3 frames.
	for (int i = 0; i < 3; ++i)
		EXPECT_FALSE(m.due());
	EXPECT_TRUE(m.due());
}

TEST(HeadingMonitor, KeptAcquisitionGoesSteadyAndCatchesALateReversal)
{
	HeadingMonitor m;
	ASSERT_TRUE(m.configure(config()));
	m.restart();
	for (int i = 0; i < 4; ++i)
		EXPECT_FALSE(frame(m, -0.05f, 0.5f)); // the tracked heading fits better: kept
	EXPECT_EQ(m.phase(), HeadingMonitor::Phase::Steady);
	for (int i = 0; i < 20; ++i)
		EXPECT_FALSE(frame(m, -0.05f, 0.5f));
	// The track reverses: the turned fit wins from now on. The sliding
	// window needs enough new frames to outweigh the old ones.
	int turnedAt = -1;
	for (int i = 0; i < 10 && turnedAt < 0; ++i)
		if (frame(m, 0.06f, -0.3f))
			turnedAt = i;
	EXPECT_GE(turnedAt, 2); // not on the first frame of new evidence
	EXPECT_LE(turnedAt, 3); // but within the window
}

TEST(HeadingMonitor, SteadyPhaseNeedsTheStricterMarginAndAgreement)
{
	HeadingMonitor m;
	ASSERT_TRUE(m.configure(config()));
	m.restart();
	for (int i = 0; i < 4; ++i)
		frame(m, -0.05f, 0.5f);
	ASSERT_EQ(m.phase(), HeadingMonitor::Phase::Steady);
	// Above the acquisition margin, below the steady one: kept.
	for (int i = 0; i < 12; ++i)
		EXPECT_FALSE(frame(m, 0.008f, -0.3f));
	// Above the steady margin, but the turned pose disagrees with its fit.
	for (int i = 0; i < 12; ++i)
		EXPECT_FALSE(frame(m, 0.05f, 0.9f));
	// Both: turn.
	bool turned = false;
	for (int i = 0; i < 4 && !turned; ++i)
		turned = frame(m, 0.05f, 0.0f);
	EXPECT_TRUE(turned);
}

TEST(HeadingMonitor, PeriodSpacesTheSteadyChecks)
{
	HeadingMonitorConfig c = config();
	c.period = 3;
	HeadingMonitor m;
	ASSERT_TRUE(m.configure(c));
	m.restart();
	for (int i = 0; i < 4; ++i)
		frame(m, -0.05f, 0.5f);
	int checks = 0;
	for (int i = 0; i < 30; ++i)
		checks += m.due();
	EXPECT_EQ(checks, 10);
}

TEST(HeadingMonitor, OffAndBadConfigs)
{
	HeadingMonitor m;
	HeadingMonitorConfig c = config();
	c.window = 0;
	ASSERT_TRUE(m.configure(c));
	m.restart();
	EXPECT_FALSE(m.due());
	c.window = HeadingMonitor::kMaxWindow + 1;
	EXPECT_FALSE(m.configure(c));
	c = config();
	c.period = 0;
	EXPECT_FALSE(m.configure(c));
	// No steady phase: after the acquisition the monitor stops.
	c = config();
	c.steadyMargin = -1.f;
	ASSERT_TRUE(m.configure(c));
	m.restart();
	for (int i = 0; i < 4; ++i)
		frame(m, -0.05f, 0.5f);
	EXPECT_EQ(m.phase(), HeadingMonitor::Phase::Off);
	EXPECT_FALSE(m.due());
}

// The acquisition's agreement bound: a turned fit that wins with a mean log
// ratio of 0.2 turns under a bound of 0.3, not under 0.
TEST(HeadingMonitor, AcquisitionAgreementBound)
{
	for (const float bound : { 0.3f, 0.f }) {
		HeadingMonitorConfig c = config();
		c.acquireMaxLogRatio = bound;
		HeadingMonitor m;
		ASSERT_TRUE(m.configure(c));
		m.restart();
		bool turned = false;
		for (int i = 0; i < 4; ++i)
			turned = frame(m, 0.05f, 0.2f) || turned;
		EXPECT_EQ(turned, bound > 0.2f) << "bound " << bound;
	}
}

// The early turn of the acquisition phase: from earlyChecks checks on, a mean
// gain above earlyMargin turns before the window is full; a gain between the
// two margins waits for the full window; the agreement bound holds for the
// early turn too; the steady phase never turns early.
TEST(HeadingMonitor, EarlyTurnOnAClearGainOnlyInTheAcquisition)
{
	HeadingMonitorConfig c = config();
	c.window = 8;
	c.earlyChecks = 3;
	c.earlyMargin = 0.03f;
	HeadingMonitor m;
	ASSERT_TRUE(m.configure(c));

	m.restart();
	EXPECT_FALSE(frame(m, 0.05f, -0.2f));
	EXPECT_FALSE(frame(m, 0.05f, -0.2f)); // 2 checks: too few even for a clear gain
	EXPECT_TRUE(frame(m, 0.05f, -0.2f));  // 3rd: mean 0.05 > 0.03, turn
	m.turned();

	m.restart();
	int turnedAt = -1;
	for (int i = 0; i < 8 && turnedAt < 0; ++i)
		if (frame(m, 0.02f, -0.2f)) // above the acquisition margin, below the early one
			turnedAt = i;
	EXPECT_EQ(turnedAt, 7); // at the full window only

	m.restart();
	for (int i = 0; i < 7; ++i)
		EXPECT_FALSE(frame(m, 0.05f, 0.5f)); // clear gain but the turned pose disagrees with its fit
	EXPECT_FALSE(frame(m, 0.05f, 0.5f));
	EXPECT_EQ(m.phase(), HeadingMonitor::Phase::Steady);
	// Steady, its window empty: clear checks turn only once it is full.
	turnedAt = -1;
	for (int i = 0; i < 8 && turnedAt < 0; ++i)
		if (frame(m, 0.2f, -0.3f))
			turnedAt = i;
	EXPECT_EQ(turnedAt, 7);

	HeadingMonitorConfig bad = c;
	bad.earlyChecks = -1;
	EXPECT_FALSE(m.configure(bad));
}
