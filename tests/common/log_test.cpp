// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/log.h"

#include <gtest/gtest.h>

using namespace pirouette::log;

namespace {
uint64_t gFakeNow = 0;
uint64_t fakeNow() { return gFakeNow; }
} // namespace

TEST(Log, ParsesLevelSpecs)
{
	EXPECT_TRUE(parseLevels("warn"));
	EXPECT_FALSE(enabled(Category::Camera, Level::Info));
	EXPECT_TRUE(enabled(Category::Camera, Level::Error));
	EXPECT_TRUE(parseLevels("Camera=debug,tracker=error"));
	EXPECT_TRUE(enabled(Category::Camera, Level::Debug));
	EXPECT_FALSE(enabled(Category::Tracker, Level::Warn));
	EXPECT_FALSE(parseLevels("Camera=loud"));
	EXPECT_FALSE(parseLevels("Nope=info"));
	setAllLevels(Level::Info);
}

TEST(Log, RateLimitCountsSuppressedRecords)
{
	setTimeSource(fakeNow);
	setRateLimit(3);
	setAllLevels(Level::Off); // nothing printed; write() still applies the limiter
	uint64_t before = suppressedCount();
	for (int i = 0; i < 10; ++i)
		write(Category::Loop, Level::Info, "frame %d", i);
	EXPECT_EQ(suppressedCount() - before, 7u);
	gFakeNow += 2000000000ull; // a new one-second window
	write(Category::Loop, Level::Info, "again");
	EXPECT_EQ(suppressedCount() - before, 7u);
	drain();
	setRateLimit(0);
	setTimeSource(nullptr);
	setAllLevels(Level::Info);
}
