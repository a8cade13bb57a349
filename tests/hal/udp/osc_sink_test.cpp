// SPDX-License-Identifier: Apache-2.0
#include "pirouette/udp/osc_sink.h"

#include <arpa/inet.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "manual_clock.h"

namespace pirouette::udp {
namespace {

class FakeUdpIo : public UdpIo
{
public:
	int open(const SocketOptions &o) override
	{
		opened = o;
		return failOpen ? -EMFILE : 5;
	}
	int close(int) override
	{
		++closes;
		return 0;
	}
	int sendTo(int, const void *data, size_t size, const Endpoint &e) override
	{
		to = e;
		if (!errnos.empty()) {
			int err = errnos.front();
			errnos.pop_front();
			return -err;
		}
		last.assign(static_cast<const uint8_t *>(data), static_cast<const uint8_t *>(data) + size);
		return static_cast<int>(size);
	}
	SocketOptions opened;
	Endpoint to;
	bool failOpen = false;
	int closes = 0;
	std::deque<int> errnos;
	std::vector<uint8_t> last;
};

TEST(OscWriter, EncodesPaddingAndBigEndian)
{
	uint8_t buf[64];
	OscWriter w(buf, sizeof(buf));
	w.beginMessage("/ab", "if");
	w.i(0x01020304);
	w.f(1.0f);
	w.endMessage();
	ASSERT_TRUE(w.ok());
	const uint8_t expect[] = { '/', 'a', 'b', 0, ',', 'i', 'f', 0, 1, 2, 3, 4, 0x3f, 0x80, 0, 0 };
	ASSERT_EQ(w.size(), sizeof(expect));
	EXPECT_EQ(std::memcmp(buf, expect, sizeof(expect)), 0);

	OscWriter b(buf, sizeof(buf));
	b.beginBundle();
	b.beginMessage("/abcd", "");
	b.endMessage();
	ASSERT_TRUE(b.ok());
	// "#bundle\0" + timetag 1 + size 12 + "/abcd\0\0\0" + ",\0\0\0"
	EXPECT_EQ(b.size(), 8u + 8u + 4u + 8u + 4u);
	EXPECT_EQ(buf[15], 1);
	EXPECT_EQ(buf[19], 12);

	OscWriter small(buf, 10);
	small.beginMessage("/a/long/address", "i");
	small.i(1);
	EXPECT_FALSE(small.ok());
}

TEST(OscSink, BundlesFitOneDatagram)
{
	FakeUdpIo io;
	hal::test::ManualClock clock;
	hal::PoseMessage p;
	p.bonesValid = 1;
	uint8_t buf0[4096];
	for (auto schema : { OscSinkOptions::Schema::Pirouette, OscSinkOptions::Schema::Vmc }) {
		OscSinkOptions o;
		o.schema = schema;
		// The longest root the options hold.
		std::memset(o.root, 'r', sizeof(o.root) - 1);
		o.root[0] = '/';
		OscSink sink(io, clock, o);
		EXPECT_EQ(sink.datagrams(p), schema == OscSinkOptions::Schema::Vmc ? 1 : 3);
		for (int part = 0; part < sink.datagrams(p); ++part) {
			uint8_t buf[4096];
			size_t n = sink.encode(p, part, buf, sizeof(buf));
			EXPECT_GT(n, 0u);
			EXPECT_LE(n, kMaxDatagram) << "fits a 1500-byte MTU";
			std::printf("schema %d bundle %d (31-char root): %zu bytes\n", static_cast<int>(schema), part,
				    n);
		}
		EXPECT_EQ(sink.encode(p, sink.datagrams(p), buf0, sizeof(buf0)), 0u);
	}
}

TEST(OscSink, UnicastMulticastAndBadAddresses)
{
	FakeUdpIo io;
	hal::test::ManualClock clock;
	OscSinkOptions o;
	{
		OscSink sink(io, clock, o);
		ASSERT_TRUE(sink.open());
		EXPECT_FALSE(io.opened.multicast);
		EXPECT_EQ(sink.open().code(), -EBUSY);
	}
	std::strcpy(o.host, "239.255.42.99");
	std::strcpy(o.multicastInterface, "192.168.7.2");
	o.multicastTtl = 4;
	{
		OscSink sink(io, clock, o);
		ASSERT_TRUE(sink.open());
		EXPECT_TRUE(io.opened.multicast);
		EXPECT_EQ(io.opened.ttl, 4);
		EXPECT_EQ(io.opened.interfaceBe, inet_addr("192.168.7.2"));
		ASSERT_TRUE(sink.publish(hal::PoseMessage{}));
		EXPECT_EQ(io.to.addrBe, inet_addr("239.255.42.99"));
		EXPECT_EQ(io.to.port, 9000);
	}
	// Host names resolve once at open() (getaddrinfo); one that does not
	// fails there with the reason (RFC 6761: .invalid never resolves).
	std::strcpy(o.host, "localhost");
	std::strcpy(o.multicastInterface, "");
	{
		OscSink sink(io, clock, o);
		ASSERT_TRUE(sink.open());
		EXPECT_FALSE(io.opened.multicast);
		ASSERT_TRUE(sink.publish(hal::PoseMessage{}));
		EXPECT_EQ(io.to.addrBe, inet_addr("127.0.0.1"));
	}
	std::strcpy(o.host, "no-such-host.invalid");
	{
		const Status s = OscSink(io, clock, o).open();
		EXPECT_EQ(s.code(), -EHOSTUNREACH);
		EXPECT_NE(std::string(s.message()).find("does not resolve"), std::string::npos) << s.message();
	}
	std::strcpy(o.host, "");
	EXPECT_EQ(OscSink(io, clock, o).open().code(), -EHOSTUNREACH);
	std::strcpy(o.host, "127.0.0.1");
	o.port = 0;
	EXPECT_EQ(OscSink(io, clock, o).open().code(), -EINVAL);
	o.port = 9000;
	std::strcpy(o.root, "nope");
	EXPECT_EQ(OscSink(io, clock, o).open().code(), -EINVAL);
	std::strcpy(o.root, "/p");
	io.failOpen = true;
	EXPECT_EQ(OscSink(io, clock, o).open().code(), -EMFILE);
}

TEST(OscSink, FullSocketBufferDropsAndCounts)
{
	FakeUdpIo io;
	hal::test::ManualClock clock;
	OscSink sink(io, clock, OscSinkOptions{});
	EXPECT_EQ(sink.publish(hal::PoseMessage{}).code(), -EBUSY);
	ASSERT_TRUE(sink.open());
	io.errnos = { EAGAIN, ENOBUFS, ENETUNREACH };
	EXPECT_TRUE(sink.publish(hal::PoseMessage{}));
	EXPECT_TRUE(sink.publish(hal::PoseMessage{}));
	EXPECT_EQ(sink.publish(hal::PoseMessage{}).code(), -ENETUNREACH);
	EXPECT_TRUE(sink.publish(hal::PoseMessage{}));
	EXPECT_EQ(sink.stats().dropped, 2u);
	EXPECT_EQ(sink.stats().errors, 1u);
	EXPECT_EQ(sink.stats().sent, 1u);
}

TEST(OscSink, FillsTransmitTimeFromTheClock)
{
	FakeUdpIo io;
	hal::test::ManualClock clock(77'000'000'000);
	OscSink sink(io, clock, OscSinkOptions{});
	ASSERT_TRUE(sink.open());
	ASSERT_TRUE(sink.publish(hal::PoseMessage{}));
	// /pirouette/frame ,hhhi is the first element: publishNs at offset
	// 16 (bundle header) + 4 (size) + 20 (address) + 8 (tags) + 16.
	ASSERT_GT(io.last.size(), 72u);
	int64_t v = 0;
	for (int i = 0; i < 8; ++i)
		v = (v << 8) | io.last[16 + 4 + 20 + 8 + 16 + static_cast<size_t>(i)];
	EXPECT_EQ(v, 77'000'000'000);
}

} // namespace
} // namespace pirouette::udp
