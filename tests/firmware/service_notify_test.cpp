// SPDX-License-Identifier: Apache-2.0
// The sd_notify protocol as systemd reads it: a datagram socket bound where
// $NOTIFY_SOCKET says (path and abstract), the watchdog rate, the
// environment's edge cases.
#include "service_notify.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/common/testing/alloc_tripwire.h"

using pirouette::firmware::ServiceNotifier;

namespace {

// The service manager's end: a bound datagram socket.
class Manager
{
public:
	explicit Manager(const std::string &name) : name_(name)
	{
		fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0);
		sockaddr_un sa{};
		sa.sun_family = AF_UNIX;
		std::memcpy(sa.sun_path, name.data(), name.size());
		socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
		if (name[0] == '@')
			sa.sun_path[0] = '\0';
		else {
			::unlink(name.c_str());
			len += 1;
		}
		bound_ = ::bind(fd_, reinterpret_cast<sockaddr *>(&sa), len) == 0;
		::setenv("NOTIFY_SOCKET", name.c_str(), 1);
	}
	~Manager()
	{
		::close(fd_);
		if (name_[0] == '/')
			::unlink(name_.c_str());
		::unsetenv("NOTIFY_SOCKET");
		::unsetenv("WATCHDOG_USEC");
		::unsetenv("WATCHDOG_PID");
	}
	bool bound() const { return bound_; }
	// The next datagram, "" when none is waiting.
	std::string next()
	{
		char buf[512];
		const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
		return n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string();
	}

private:
	std::string name_;
	int fd_ = -1;
	bool bound_ = false;
};

} // namespace

TEST(ServiceNotify, NoSocketIsANoOp)
{
	::unsetenv("NOTIFY_SOCKET");
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	EXPECT_FALSE(n.active());
	EXPECT_TRUE(n.ready());
	EXPECT_TRUE(n.status("tracking"));
	EXPECT_TRUE(n.watchdog(0));
}

TEST(ServiceNotify, PathSocketReceivesReadyStatusStopping)
{
	Manager m(testing::TempDir() + "/notify_" + std::to_string(::getpid()));
	ASSERT_TRUE(m.bound());
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	ASSERT_TRUE(n.active());
	ASSERT_TRUE(n.ready());
	EXPECT_EQ(m.next(), "READY=1");
	ASSERT_TRUE(n.status("tracking, 30.0 fps"));
	EXPECT_EQ(m.next(), "STATUS=tracking, 30.0 fps");
	EXPECT_FALSE(n.status("two\nlines")) << "a newline would start a second assignment";
	EXPECT_EQ(m.next(), "");
	ASSERT_TRUE(n.stopping());
	EXPECT_EQ(m.next(), "STOPPING=1");
}

TEST(ServiceNotify, AbstractSocket)
{
	Manager m("@pirouette-notify-test-" + std::to_string(::getpid()));
	ASSERT_TRUE(m.bound());
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	ASSERT_TRUE(n.ready());
	EXPECT_EQ(m.next(), "READY=1");
}

// WATCHDOG=1 at most twice per WatchdogSec=, and only for the process the
// manager named.
TEST(ServiceNotify, WatchdogIsRateLimitedToHalfTheInterval)
{
	Manager m(testing::TempDir() + "/notify_wd_" + std::to_string(::getpid()));
	::setenv("WATCHDOG_USEC", "2000000", 1);
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	EXPECT_EQ(n.watchdogIntervalNs(), 2'000'000'000);
	int pings = 0;
	for (int64_t t = 0; t <= 10'000'000'000; t += 33'333'333) { // 10 s of frames at 30 Hz
		ASSERT_TRUE(n.watchdog(t));
		while (m.next() == "WATCHDOG=1")
			++pings;
	}
	EXPECT_EQ(pings, 10) << "one ping per second at WatchdogSec=2";
}

TEST(ServiceNotify, WatchdogForAnotherPidIsIgnored)
{
	Manager m(testing::TempDir() + "/notify_pid_" + std::to_string(::getpid()));
	::setenv("WATCHDOG_USEC", "2000000", 1);
	::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	EXPECT_EQ(n.watchdogIntervalNs(), 0);
	ASSERT_TRUE(n.watchdog(0));
	EXPECT_EQ(m.next(), "");
}

TEST(ServiceNotify, BadEnvironmentIsRefused)
{
	::setenv("NOTIFY_SOCKET", "relative/path", 1);
	ServiceNotifier a;
	EXPECT_FALSE(a.init());
	::setenv("NOTIFY_SOCKET", "@x", 1);
	::setenv("WATCHDOG_USEC", "12abc", 1);
	ServiceNotifier b;
	EXPECT_FALSE(b.init());
	::unsetenv("NOTIFY_SOCKET");
	::unsetenv("WATCHDOG_USEC");
}

TEST(ServiceNotify, NoAllocationAfterInit)
{
	Manager m(testing::TempDir() + "/notify_na_" + std::to_string(::getpid()));
	::setenv("WATCHDOG_USEC", "1000000", 1);
	ServiceNotifier n;
	ASSERT_TRUE(n.init());
	namespace tw = pirouette::common::tripwire;
	tw::reset();
	{
		tw::Scope armed;
		for (int i = 0; i < 1000; ++i) {
			(void)n.watchdog(int64_t{ i } * 33'333'333);
			(void)n.status("tracking");
		}
	}
	EXPECT_EQ(tw::allocations(), 0u);
}
