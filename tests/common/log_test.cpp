// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/log.h"

#include <fcntl.h>
#include <unistd.h>

#include <string>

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

TEST(Log, RateLimitIsPerCallSite)
{
	setTimeSource(fakeNow);
	setRateLimit(3);
	setAllLevels(Level::Info);
	const int null = ::open("/dev/null", O_WRONLY);
	setOutput(null);
	gFakeNow += 5000000000ull;
	const uint64_t before = suppressedCount();
	// A flood from one site does not silence another.
	for (int i = 0; i < 10; ++i)
		PLOG(Loop, Info, "flood %d", i);
	for (int i = 0; i < 10; ++i)
		PLOG(Loop, Info, "other %d", i);
	EXPECT_EQ(suppressedCount() - before, 14u) << "3 of 10 from each site";
	drain();
	setOutput(-1);
	::close(null);
	setRateLimit(0);
	setTimeSource(nullptr);
}

TEST(Log, DrainerWritesOutsideTheCallersThread)
{
	char path[] = "/tmp/pirouette_log_test_XXXXXX";
	const int fd = ::mkstemp(path);
	ASSERT_GE(fd, 0);
	setOutput(fd);
	setAllLevels(Level::Info);
	ASSERT_TRUE(startDrainer());
	const uint64_t flushes = callerFlushes(), drained = drainedRecords();
	for (int i = 0; i < 50; ++i)
		PLOG(Loop, Info, "record %d", i);
	stopDrainer();
	EXPECT_EQ(callerFlushes(), flushes) << "no write(2) on the caller's thread";
	EXPECT_EQ(drainedRecords() - drained, 50u);
	setOutput(-1);
	::lseek(fd, 0, SEEK_SET);
	std::string text(8192, '\0');
	const ssize_t n = ::read(fd, text.data(), text.size());
	::close(fd);
	::unlink(path);
	ASSERT_GT(n, 0);
	text.resize(size_t(n));
	int lines = 0;
	for (char ch : text)
		lines += ch == '\n';
	EXPECT_EQ(lines, 50);
	EXPECT_NE(text.find("[Loop] info: record 49"), std::string::npos);
	// Without a drainer and a rate limit (tools), write() prints at once.
	const int null = ::open("/dev/null", O_WRONLY);
	setOutput(null);
	PLOG(Loop, Info, "now");
	EXPECT_EQ(callerFlushes(), flushes + 1);
	setOutput(-1);
	::close(null);
}
