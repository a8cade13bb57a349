// SPDX-License-Identifier: Apache-2.0
// MqttStatusSink against a real mosquitto broker started here on 127.0.0.1
// and read back with the real client (mosquitto_sub / mosquitto_pub): the
// retained status, the last will of a box that dies, the clean "offline",
// commands, and a broker that is down at start and comes later.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "pirouette/hal/mqtt/mqtt_status.h"

using namespace pirouette;
using namespace std::chrono_literals;

namespace {

bool onPath(const char *tool)
{
	return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0;
}

int freePort()
{
	const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
	sockaddr_in a{};
	a.sin_family = AF_INET;
	a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	socklen_t len = sizeof(a);
	::bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof(a));
	::getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len);
	::close(fd);
	return ntohs(a.sin_port);
}

bool portOpen(int port)
{
	const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
	sockaddr_in a{};
	a.sin_family = AF_INET;
	a.sin_port = htons(static_cast<uint16_t>(port));
	a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	const bool ok = ::connect(fd, reinterpret_cast<sockaddr *>(&a), sizeof(a)) == 0;
	::close(fd);
	return ok;
}

// A broker of our own: anonymous, loopback only, no persistence.
class Broker
{
public:
	explicit Broker(int port) : port_(port)
	{
		conf_ = testing::TempDir() + "/mosquitto_" + std::to_string(::getpid()) + "_" + std::to_string(port) +
			".conf";
		std::ofstream(conf_) << "listener " << port << " 127.0.0.1\nallow_anonymous true\npersistence false\n";
	}
	~Broker()
	{
		stop();
		::unlink(conf_.c_str());
	}
	bool start()
	{
		pid_ = ::fork();
		if (pid_ == 0) {
			const int devnull = ::open("/dev/null", O_WRONLY);
			::dup2(devnull, 1);
			::dup2(devnull, 2);
			::execlp("mosquitto", "mosquitto", "-c", conf_.c_str(), static_cast<char *>(nullptr));
			::_exit(127);
		}
		for (int i = 0; i < 200; ++i) { // up to 10 s for the broker to listen
			if (portOpen(port_))
				return true;
			std::this_thread::sleep_for(50ms);
		}
		return false;
	}
	void stop()
	{
		if (pid_ > 0) {
			::kill(pid_, SIGTERM);
			::waitpid(pid_, nullptr, 0);
			pid_ = -1;
		}
	}
	int port() const { return port_; }

private:
	int port_;
	pid_t pid_ = -1;
	std::string conf_;
};

// The retained message of a topic, read by mosquitto_sub ("" if none in 5 s).
std::string retained(int port, const std::string &topic)
{
	const std::string cmd = "mosquitto_sub -h 127.0.0.1 -p " + std::to_string(port) + " -t '" + topic +
				"' -C 1 -W 5 --retained-only 2>/dev/null";
	FILE *p = ::popen(cmd.c_str(), "r");
	std::string out;
	char buf[4096];
	size_t n;
	while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0)
		out.append(buf, n);
	::pclose(p);
	while (!out.empty() && out.back() == '\n')
		out.pop_back();
	return out;
}

template<typename F>
bool within(std::chrono::milliseconds limit, F cond)
{
	const auto end = std::chrono::steady_clock::now() + limit;
	while (std::chrono::steady_clock::now() < end) {
		if (cond())
			return true;
		std::this_thread::sleep_for(20ms);
	}
	return cond();
}

hal::StatusRecord record(uint64_t frames)
{
	hal::StatusRecord r;
	r.state = hal::BoxState::Tracking;
	r.fps = 30.f;
	r.frames = frames;
	r.uptimeS = frames / 30;
	return r;
}

mqtt::MqttConfig config(int port, const char *id)
{
	mqtt::MqttConfig c;
	c.port = port;
	c.boxId = id;
	c.keepaliveS = 5;
	return c;
}

} // namespace

TEST(Mqtt, RetainedStatusAndCleanOffline)
{
	Broker b(freePort());
	ASSERT_TRUE(b.start());
	mqtt::MqttStatusSink s;
	std::string err;
	ASSERT_TRUE(s.init(config(b.port(), "kiosk-01"), &err)) << err;
	ASSERT_TRUE(within(10s, [&] { return s.connected(); }));
	ASSERT_TRUE(s.publish(record(300)));
	ASSERT_TRUE(within(5s, [&] {
		return retained(b.port(), "pirouette/kiosk-01/status").find("\"frames\":300") != std::string::npos;
	}));
	const std::string st = retained(b.port(), "pirouette/kiosk-01/status");
	EXPECT_NE(st.find("\"box\":\"kiosk-01\""), std::string::npos) << st;
	EXPECT_NE(st.find("\"state\":\"tracking\""), std::string::npos) << st;
	s.close();
	EXPECT_EQ(retained(b.port(), "pirouette/kiosk-01/status"), "offline");
}

// A box that dies without a goodbye: the broker publishes the will.
TEST(Mqtt, LastWillOfABoxThatDies)
{
	Broker b(freePort());
	ASSERT_TRUE(b.start());
	const pid_t child = ::fork();
	if (child == 0) {
		mqtt::MqttStatusSink s;
		std::string err;
		if (!s.init(config(b.port(), "kiosk-02"), &err))
			::_exit(2);
		for (int i = 0; i < 500 && !s.connected(); ++i)
			std::this_thread::sleep_for(20ms);
		if (!s.publish(record(30)))
			::_exit(3);
		std::this_thread::sleep_for(500ms);
		::_exit(0); // no disconnect: the kernel closes the socket
	}
	int status = 0;
	::waitpid(child, &status, 0);
	ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
	EXPECT_TRUE(within(10s, [&] { return retained(b.port(), "pirouette/kiosk-02/status") == "offline"; }));
}

TEST(Mqtt, CommandsArrive)
{
	Broker b(freePort());
	ASSERT_TRUE(b.start());
	mqtt::MqttStatusSink s;
	std::string err;
	ASSERT_TRUE(s.init(config(b.port(), "kiosk-03"), &err)) << err;
	ASSERT_TRUE(within(10s, [&] { return s.connected(); }));
	std::this_thread::sleep_for(200ms); // the subscription follows the connect
	const std::string pub =
		"mosquitto_pub -h 127.0.0.1 -p " + std::to_string(b.port()) + " -t pirouette/kiosk-03/cmd -m ";
	ASSERT_EQ(std::system((pub + "relearn-background").c_str()), 0);
	ASSERT_EQ(std::system((pub + "reboot-now").c_str()), 0);
	ASSERT_EQ(std::system((pub + "status").c_str()), 0);
	mqtt::Command got[2] = {};
	int n = 0;
	ASSERT_TRUE(within(5s, [&] {
		mqtt::Command c = s.pollCommand();
		if (c != mqtt::Command::None && n < 2)
			got[n++] = c;
		return n == 2;
	}));
	EXPECT_EQ(got[0], mqtt::Command::RelearnBackground);
	EXPECT_EQ(got[1], mqtt::Command::PublishStatus);
	EXPECT_TRUE(within(2s, [&] { return s.counters().unknownCommands.load() == 1; }));
	s.close();
}

// The broker is down when the box starts: init succeeds, publish says "not
// connected", and the sink connects by itself once the broker is up.
TEST(Mqtt, BrokerThatComesLater)
{
	const int port = freePort();
	mqtt::MqttStatusSink s;
	std::string err;
	ASSERT_TRUE(s.init(config(port, "kiosk-04"), &err)) << err;
	EXPECT_FALSE(s.publish(record(1)));
	Broker b(port);
	ASSERT_TRUE(b.start());
	ASSERT_TRUE(within(40s, [&] { return s.connected(); })) << "reconnect back-off is at most 30 s";
	ASSERT_TRUE(s.publish(record(2)));
	EXPECT_TRUE(within(5s, [&] {
		return retained(port, "pirouette/kiosk-04/status").find("\"frames\":2") != std::string::npos;
	}));
	s.close();
}

TEST(Mqtt, BadConfigIsNamed)
{
	mqtt::MqttStatusSink s;
	std::string err;
	EXPECT_FALSE(s.init(config(1883, "has/slash"), &err));
	EXPECT_NE(err.find("mqtt.box_id"), std::string::npos) << err;
	mqtt::MqttStatusSink t;
	EXPECT_FALSE(t.init(config(0, "ok"), &err));
	EXPECT_NE(err.find("mqtt.port"), std::string::npos) << err;
}

int main(int argc, char **argv)
{
	if (!onPath("mosquitto") || !onPath("mosquitto_sub") || !onPath("mosquitto_pub")) {
		std::printf(
			"SKIPPED: mosquitto / mosquitto-clients not installed (toolchain/setup-deps.sh host installs them)\n");
		return 77;
	}
	::signal(SIGPIPE, SIG_IGN);
	testing::InitGoogleTest(&argc, argv);
	return RUN_ALL_TESTS();
}
